"""A garment with known detail and its rendered guidance: the ground truth of the deformer's accuracy benchmark.

The known garment is the smooth template subdivided and displaced along its normals by a hem flare (a contour
change the masks show), pleats and a horizontal fold (detail only shading and normals show). Its guidance is
rendered as the splats stage would deliver it: a mask, camera-facing normals and Lambert-shaded RGB. Like the
Gaussians' renders, which are blurry where an opening shows the garment's inside, the guidance sees each opening
as covered by a lid: this is the unreliable hole-region guidance the paper's hole loss exists for.
"""

from __future__ import annotations

import numpy as np
import torch
import trimesh

from pipeline.deform.guidance import Guidance
from pipeline.deform.render_ops import vertex_normals
from pipeline.geometry import boundary_loops
from pipeline.render.cameras import Cameras
from pipeline.render.mesh_raster import interpolate, rasterize

LIGHT_DIR = np.array([0.3, 0.8, 0.52])


def detailed_garment(
    verts: np.ndarray,
    faces: np.ndarray,
    pleat_count: int = 14,
    pleat_depth_m: float = 0.012,
    flare_m: float = 0.03,
    fold_depth_m: float = 0.01,
) -> tuple[np.ndarray, np.ndarray]:
    """The template ``[V, 3]`` / ``[F, 3]`` subdivided once and displaced by flare, pleats and a fold.

    Pleats run along Y, grow from nothing at the top to full depth at the bottom; the fold is a band at 40% height.
    """
    sub_v, sub_f = trimesh.remesh.subdivide(np.asarray(verts, float), np.asarray(faces))
    mesh = trimesh.Trimesh(sub_v, sub_f, process=False)
    normals = np.asarray(mesh.vertex_normals)
    centre = sub_v.mean(0)
    y = sub_v[:, 1]
    down = (y.max() - y) / max(y.max() - y.min(), 1e-9)  # 0 at the top, 1 at the bottom
    azimuth = np.arctan2(sub_v[:, 0] - centre[0], sub_v[:, 2] - centre[2])
    pleats = pleat_depth_m * np.sin(pleat_count * azimuth) * down
    fold = -fold_depth_m * np.exp(-(((down - 0.4) / 0.06) ** 2))
    offset = flare_m * down**2 + pleats + fold
    return sub_v + normals * offset[:, None], np.asarray(sub_f, dtype=np.int64)


def cap_openings(verts: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Close every boundary loop with a fan around its centroid, oriented like the surface around it."""
    new_verts, new_faces = [np.asarray(verts, float)], [np.asarray(faces, np.int64)]
    count = len(verts)
    for loop in boundary_loops(faces):
        nxt = np.roll(loop, -1)
        # The loop follows its faces' half-edges a -> b; the lid uses each edge the other way round.
        new_faces.append(np.stack([nxt, loop, np.full_like(loop, count)], axis=1))
        new_verts.append(np.asarray(verts, float)[loop].mean(0, keepdims=True))
        count += 1
    return np.concatenate(new_verts), np.concatenate(new_faces)


def render_guidance(
    verts: np.ndarray, faces: np.ndarray, cameras: Cameras, albedo=(0.7, 0.25, 0.2), lidded_openings: bool = True
) -> Guidance:
    """Guidance views of a known mesh: binary mask, camera-facing world normals, Lambert RGB on white.

    With ``lidded_openings`` (the default) the openings are rendered closed, as blurry Gaussians show them.
    """
    if lidded_openings:
        verts, faces = cap_openings(verts, faces)
    v = torch.as_tensor(verts, dtype=torch.float32)
    f = torch.as_tensor(faces, dtype=torch.int64)
    with torch.no_grad():
        raster = rasterize(v, f, cameras=cameras)
        covered = raster.face_id >= 0
        normals = interpolate(vertex_normals(v, f), raster)
        normals = normals / normals.norm(dim=-1, keepdim=True).clamp_min(1e-8)
        positions = interpolate(v, raster)
        view = positions - cameras.centers[:, None, None, :]
        # A normal estimator (or camera-facing Gaussians) never reports a surface turned away from the camera.
        facing_away = (normals * view).sum(-1, keepdim=True) > 0
        normals = torch.where(facing_away, -normals, normals) * covered[..., None]
        light = torch.tensor(LIGHT_DIR / np.linalg.norm(LIGHT_DIR), dtype=torch.float32)
        shade = 0.35 + 0.65 * (normals @ light).clamp_min(0.0)
        rgb = shade[..., None] * torch.tensor(albedo, dtype=torch.float32)
        rgb = torch.where(covered[..., None], rgb, torch.ones_like(rgb))
    return Guidance(cameras, rgb, covered.float(), normals)
