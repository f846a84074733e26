"""Tangent-space normal map: detail finer than the mesh (paper §3.4), baked into the base colour's UV layout.

The guidance views carry normal maps (views.npz ``normals``: world frame, facing the camera). Each texel's surface
point is looked up in every view that sees it (mesh depth test, garment mask), the views' normals are averaged
with weights that favour head-on views, and the result is written relative to the mesh's own interpolated frame,
so a renderer adds only what the mesh lacks.

The frame is the one glTF viewers build (Khronos sample viewer, three.js): per vertex a unit normal ``N`` and a
unit tangent ``T`` with handedness ``w``, bitangent ``cross(N, T) * w`` per vertex; each is interpolated over the
triangle and normalised per pixel, and the shader's normal is ``normalize([T B N] @ n_ts)``. The bake inverts that
matrix exactly, so a viewer that reads our TANGENT attribute shows the baked normals. Encoding: +X along +u,
+Y along +v with v up (OpenGL / glTF convention, "green up"), ``rgb = n * 0.5 + 0.5``, stored linear.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch

from pipeline.render.cameras import Cameras
from pipeline.render.mesh_raster import rasterize
from pipeline.texture.bake import dilate_gutters, texel_raster
from pipeline.texture.uv import UVMesh

FLAT_RGB = (0.5, 0.5, 1.0)
"""The encoded tangent-space normal (0, 0, 1): no change to the mesh's shading."""
MIN_TANGENT_Z = 0.05
"""Smallest z a baked tangent-space normal keeps: a normal at or past the surface's horizon would shade a
front face as a back face, so it is tilted back above it."""


def vertex_tangents(vertices_m: np.ndarray, faces: np.ndarray, uvs: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """``[V, 4]`` float32 glTF tangents: unit ``xyz`` along +u, orthogonal to ``normals [V, 3]``, and ``w = +-1``
    so that ``cross(N, T) * w`` points along +v (``uvs [V, 2]`` v up, as xatlas and OBJ give them).

    Per triangle the UV gradient directions ``dP/du``, ``dP/dv`` are summed into its corners, each weighted by
    the triangle's area (MikkTSpace weights by corner angle; on a remeshed garment the two agree closely). A
    vertex whose sum vanishes (degenerate UVs) gets any unit vector orthogonal to its normal.
    """
    v = np.asarray(vertices_m, dtype=np.float64)
    uv = np.asarray(uvs, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    n = np.asarray(normals, dtype=np.float64)
    e1, e2 = v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]
    d1, d2 = uv[f[:, 1]] - uv[f[:, 0]], uv[f[:, 2]] - uv[f[:, 0]]
    det = d1[:, 0] * d2[:, 1] - d2[:, 0] * d1[:, 1]
    ok = np.abs(det) > 1e-14
    safe = np.where(ok, det, 1.0)[:, None]
    dp_du = (e1 * d2[:, 1:2] - e2 * d1[:, 1:2]) / safe
    dp_dv = (e2 * d1[:, 0:1] - e1 * d2[:, 0:1]) / safe
    area = 0.5 * np.linalg.norm(np.cross(e1, e2), axis=1, keepdims=True)

    def unit(x: np.ndarray) -> np.ndarray:
        return x / np.maximum(np.linalg.norm(x, axis=1, keepdims=True), 1e-30)

    weight = np.where(ok[:, None], area, 0.0)
    per_face_t, per_face_b = unit(dp_du) * weight, unit(dp_dv) * weight
    corners = f.reshape(-1)
    t_sum = np.stack([np.bincount(corners, np.repeat(per_face_t[:, k], 3), len(v)) for k in range(3)], 1)
    b_sum = np.stack([np.bincount(corners, np.repeat(per_face_b[:, k], 3), len(v)) for k in range(3)], 1)
    t = t_sum - n * (n * t_sum).sum(1, keepdims=True)
    length = np.linalg.norm(t, axis=1)
    # Fallback frame: whichever axis is least aligned with the normal, projected off it.
    axis = np.eye(3)[np.argmin(np.abs(n), axis=1)]
    fallback = unit(axis - n * (n * axis).sum(1, keepdims=True))
    t = np.where((length > 1e-12)[:, None], t / np.maximum(length, 1e-30)[:, None], fallback)
    w = np.where((np.cross(n, t) * b_sum).sum(1) < 0.0, -1.0, 1.0)
    return np.column_stack([t, w]).astype(np.float32)


def _frames(mesh: UVMesh, normals: np.ndarray, tangents: np.ndarray, face: np.ndarray, bary: np.ndarray
            ) -> np.ndarray:
    """``[P, 3, 3]`` the shader's matrix with columns ``T, B, N`` at points ``bary [P, 3]`` of ``face [P]``."""
    corners = mesh.faces[face]  # [P, 3]
    n_v = np.asarray(normals, dtype=np.float64)
    t_v = np.asarray(tangents[:, :3], dtype=np.float64)
    b_v = np.cross(n_v, t_v) * np.asarray(tangents[:, 3:4], dtype=np.float64)

    def at(attr: np.ndarray) -> np.ndarray:
        x = (bary[..., None] * attr[corners]).sum(1)
        return x / np.maximum(np.linalg.norm(x, axis=1, keepdims=True), 1e-30)

    return np.stack([at(t_v), at(b_v), at(n_v)], axis=-1)


def world_to_tangent(frames: np.ndarray, world: np.ndarray) -> np.ndarray:
    """``[P, 3]`` unit tangent-space normals whose decoding through ``frames [P, 3, 3]`` gives ``world [P, 3]``.

    Normals behind the surface (relative to the frame's N) are tilted up to ``MIN_TANGENT_Z``.
    """
    local = np.linalg.solve(frames, world[..., None])[..., 0]
    local /= np.maximum(np.linalg.norm(local, axis=1, keepdims=True), 1e-30)
    low = local[:, 2] < MIN_TANGENT_Z
    if low.any():
        xy = local[low, :2]
        xy *= (np.sqrt(1.0 - MIN_TANGENT_Z**2) / np.maximum(np.linalg.norm(xy, axis=1, keepdims=True), 1e-30))
        local[low] = np.column_stack([xy, np.full(int(low.sum()), MIN_TANGENT_Z)])
    return local


def tangent_to_world(frames: np.ndarray, local: np.ndarray) -> np.ndarray:
    """What a viewer shades with: ``normalize(frames @ local)`` for ``frames [P, 3, 3]``, ``local [P, 3]``."""
    world = (frames @ local[..., None])[..., 0]
    return world / np.maximum(np.linalg.norm(world, axis=1, keepdims=True), 1e-30)


def bake_normal_map(
    normal_at: Callable[[np.ndarray, np.ndarray], np.ndarray], mesh: UVMesh, normals: np.ndarray,
    tangents: np.ndarray, size_px: int, gutter_px: int,
) -> tuple[np.ndarray, np.ndarray]:
    """``[S, S, 3]`` float32 encoded normal map (in [0, 1]) and its ``[S, S]`` chart mask.

    Args:
        normal_at: ``(points [P, 3], mesh normals [P, 3]) -> [P, 3]`` world detail normals (any side: each is
            turned to the mesh normal's side).
        mesh: the UV mesh; ``normals [V, 3]`` and ``tangents [V, 4]`` its per-vertex frame (what the GLB stores).
        size_px, gutter_px: texture side and the dilation around charts, as for the base colour.
    """
    points, flat_index, face, bary = texel_raster(mesh, size_px)
    frames = _frames(mesh, normals, tangents, face, bary)
    detail = np.asarray(normal_at(points, frames[..., 2]), dtype=np.float64)
    detail = np.where(((detail * frames[..., 2]).sum(1) < 0)[:, None], -detail, detail)
    local = world_to_tangent(frames, detail)
    image = np.empty((size_px * size_px, 3), dtype=np.float32)
    image[:] = FLAT_RGB
    image[flat_index] = (local * 0.5 + 0.5).astype(np.float32)
    filled = np.zeros(size_px * size_px, dtype=bool)
    filled[flat_index] = True
    image, filled = image.reshape(size_px, size_px, 3), filled.reshape(size_px, size_px)
    return dilate_gutters(image, filled, gutter_px), filled


def decode_normal_map(image: np.ndarray, mesh: UVMesh, normals: np.ndarray, tangents: np.ndarray,
                      face: np.ndarray, bary: np.ndarray) -> np.ndarray:
    """``[P, 3]`` world normals a viewer shades with at ``bary [P, 3]`` of ``face [P]``, from the encoded
    ``image [S, S, 3]`` (bilinear lookup, v up)."""
    from pipeline.texture.bake import sample_texture

    uv = (bary[..., None] * mesh.uvs[mesh.faces[face]]).sum(1)
    encoded = sample_texture(torch.as_tensor(image, dtype=torch.float32), torch.as_tensor(uv, dtype=torch.float32))
    local = encoded.double().numpy() * 2.0 - 1.0
    return tangent_to_world(_frames(mesh, normals, tangents, face, bary), local)


class ViewNormals:
    """Detail normals at surface points from normal maps of ``B`` views, visibility-tested against the mesh.

    A point counts as seen by a view when it projects inside the garment mask and its depth is within
    ``depth_tol_m`` of the mesh's own depth there (so a sleeve in front of the torso does not lend the torso its
    normals). Its normal is the mean of the seen views' normals, weighted by ``cos^2`` of the angle between the
    view ray and the mesh normal; a point no view sees keeps the mesh normal (a flat texel).
    """

    def __init__(self, verts_m: torch.Tensor, faces: torch.Tensor, cameras: Cameras, normals: torch.Tensor,
                 mask: torch.Tensor, depth_tol_m: float = 0.01, chunk: int = 8) -> None:
        self.cameras = cameras
        self.normals = normals.float()
        self.mask = mask.float()
        self.depth_tol_m = float(depth_tol_m)
        depths = []
        with torch.no_grad():
            for start in range(0, len(cameras), chunk):
                index = list(range(start, min(start + chunk, len(cameras))))
                raster = rasterize(verts_m.float(), faces, cameras=cameras[index])
                depths.append(torch.where(raster.face_id >= 0, raster.depth, torch.full_like(raster.depth, -1.0)))
        self.depth = torch.cat(depths)  # [B, H, W], -1 where the mesh covers nothing
        self.seen_share = 0.0
        """Share of the points of the last call that some view saw."""

    @torch.no_grad()
    def __call__(self, points_m: np.ndarray, mesh_normals: np.ndarray) -> np.ndarray:
        pts = torch.as_tensor(points_m, dtype=torch.float32)
        n_mesh = torch.as_tensor(mesh_normals, dtype=torch.float32)
        total = torch.zeros_like(pts)
        weight_sum = torch.zeros(len(pts))
        h, w = self.cameras.height, self.cameras.width
        pixels, depth = self.cameras.project(pts)  # [B, P, 2] (pixel centres at +0.5), [B, P]
        for b in range(len(self.cameras)):
            z = depth[b]
            col, row = pixels[b, :, 0] - 0.5, pixels[b, :, 1] - 0.5
            ci, ri = col.round().long(), row.round().long()
            inside = (z > 1e-6) & (ci >= 0) & (ci < w) & (ri >= 0) & (ri < h)
            ci, ri = ci.clamp(0, w - 1), ri.clamp(0, h - 1)
            seen = inside & (self.mask[b, ri, ci] > 0.5) & ((self.depth[b, ri, ci] - z).abs() < self.depth_tol_m)
            grid = torch.stack([(col + 0.5) / w * 2 - 1, (row + 0.5) / h * 2 - 1], -1)[None, None]
            sampled = torch.nn.functional.grid_sample(self.normals[b].permute(2, 0, 1)[None], grid,
                                                      mode="bilinear", align_corners=False)[0, :, 0].T
            # Sums of squares, not torch's vector norm: the same numbers, several times faster on [P, 3] on CPU.
            length2 = (sampled * sampled).sum(-1, keepdim=True)
            sampled = sampled * torch.rsqrt(length2.clamp_min(1e-16))
            ray = self.cameras.centers[b] - pts
            cos = (ray * n_mesh).sum(-1) * torch.rsqrt((ray * ray).sum(-1).clamp_min(1e-16))
            sampled = torch.where(((sampled * n_mesh).sum(-1) < 0)[:, None], -sampled, sampled)
            weight = torch.where(seen & (length2[:, 0] > 1e-8), cos * cos, torch.zeros_like(cos))
            total += weight[:, None] * sampled
            weight_sum += weight
        seen_any = weight_sum > 1e-6
        self.seen_share = float(seen_any.float().mean()) if len(seen_any) else 0.0
        out = torch.where(seen_any[:, None], total, n_mesh).double()
        return (out * torch.rsqrt((out * out).sum(-1, keepdim=True).clamp_min(1e-16))).numpy()


@torch.no_grad()
def held_out_normal_error_deg(image: np.ndarray, mesh: UVMesh, normals: np.ndarray, tangents: np.ndarray,
                              cameras: Cameras, reference: torch.Tensor, mask: torch.Tensor) -> tuple[float, float]:
    """Median angle (deg) to ``reference [B, H, W, 3]`` world normals over ``mask [B, H, W]`` pixels of the
    mesh's shading normal with the map ``image`` (encoded, [0, 1]) and without it (the interpolated normal)."""
    raster = rasterize(torch.as_tensor(mesh.vertices_m, dtype=torch.float32), torch.as_tensor(mesh.faces),
                       cameras=cameras)
    keep = mask.reshape(-1)[raster.fg_index] > 0.5
    if not bool(keep.any()):
        return float("nan"), float("nan")
    face, bary = raster.fg_face[keep].numpy(), raster.fg_bary[keep].double().numpy()
    ref = reference.reshape(-1, 3)[raster.fg_index[keep]].double().numpy()
    mapped = decode_normal_map(image, mesh, normals, tangents, face, bary)
    plain = _frames(mesh, normals, tangents, face, bary)[..., 2]
    ref = np.where(((ref * plain).sum(1) < 0)[:, None], -ref, ref)  # the references face the camera; ours the mesh's side

    def median_deg(a: np.ndarray) -> float:
        return float(np.median(np.degrees(np.arccos(np.clip((a * ref).sum(1), -1.0, 1.0)))))

    return median_deg(mapped), median_deg(plain)
