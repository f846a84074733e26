"""The ``cuda`` backend: thin calls into nvdiffrast (mesh) and gsplat (Gaussians) with our conventions.

Imported only when a CUDA tensor or ``backend="cuda"`` reaches a public render function. Our clip space is
nvdiffrast's (NDC y = -1 at image row 0, smaller z/w nearer) and our cameras are OpenCV world->camera like
gsplat's ``viewmats``, so nothing is flipped here. Untestable on the CPU-only CI: kept deliberately small.
"""

from __future__ import annotations

import torch

from pipeline.errors import OptionalDependencyMissing

_CONTEXTS: dict[torch.device, object] = {}


def _dr():
    try:
        import nvdiffrast.torch as dr
    except Exception as exc:  # noqa: BLE001 - a broken extension build raises anything
        raise OptionalDependencyMissing(f"backend: nvdiffrast is not importable ({exc})", field="backend") from exc
    return dr


def _context(device: torch.device):
    # One rasterizer context per device, created on first use (creating one per call costs milliseconds).
    if device not in _CONTEXTS:
        _CONTEXTS[device] = _dr().RasterizeCudaContext(device=device)
    return _CONTEXTS[device]


def rasterize(verts_clip: torch.Tensor, faces: torch.Tensor, height: int, width: int):
    from pipeline.render.mesh_raster import Raster

    dr = _dr()
    tri = faces.to(device=verts_clip.device, dtype=torch.int32).contiguous()
    rast, _ = dr.rasterize(_context(verts_clip.device), verts_clip.float().contiguous(), tri, resolution=[height, width])
    face_id = rast[..., 3].long() - 1
    fg_index = torch.nonzero(face_id.reshape(-1) >= 0).squeeze(1)
    uv = rast[..., :2].reshape(-1, 2)[fg_index]
    # nvdiffrast's (u, v) weight the triangle's first and second vertex; the third gets 1 - u - v.
    fg_bary = torch.cat([uv, 1.0 - uv.sum(-1, keepdim=True)], dim=-1)
    return Raster(face_id=face_id, verts_clip=verts_clip, faces=faces, fg_index=fg_index,
                  fg_face=face_id.reshape(-1)[fg_index], fg_bary=fg_bary, native=rast)


def interpolate(attr: torch.Tensor, raster, faces: torch.Tensor) -> torch.Tensor:
    tri = faces.to(device=attr.device, dtype=torch.int32).contiguous()
    out, _ = _dr().interpolate(attr.float().contiguous(), raster.native, tri)
    return out


def antialias(color: torch.Tensor, raster, topology_hash=None) -> torch.Tensor:
    dr = _dr()
    tri = raster.faces.to(device=color.device, dtype=torch.int32).contiguous()
    if topology_hash is None:
        topology_hash = dr.antialias_construct_topology_hash(tri)
    return dr.antialias(color.contiguous(), raster.native, raster.verts_clip.float().contiguous(), tri,
                        topology_hash=topology_hash)


def render_gaussians(means, quats, scales, opacities, colors, cameras, background, near_m, rasterize_mode):
    """gsplat's ``rasterization`` with colours and camera-facing normals as extra channels, plus expected depth."""
    try:
        import gsplat
    except Exception as exc:  # noqa: BLE001
        raise OptionalDependencyMissing(f"backend: gsplat is not importable ({exc})", field="backend") from exc
    from pipeline.render.gaussian_project import facing_normals, filter_px2

    normals = facing_normals(means, quats, scales, cameras)  # [B, N, 3]
    features = torch.cat([colors.expand(len(cameras), -1, -1), normals], dim=-1)
    backgrounds = torch.cat([background.expand(len(cameras), 3), torch.zeros(len(cameras), 3, device=means.device)],
                            dim=-1)
    rendered, alphas, _ = gsplat.rasterization(
        means=means, quats=quats, scales=scales, opacities=opacities, colors=features,
        viewmats=cameras.world_to_cam, Ks=cameras.intrinsics, width=cameras.width, height=cameras.height,
        near_plane=near_m, far_plane=cameras.far_m, render_mode="RGB+ED", backgrounds=backgrounds,
        # The CPU path's pixel filter; gsplat's "antialiased" mode compensates the opacity as ours does.
        eps2d=filter_px2(rasterize_mode), rasterize_mode=rasterize_mode,
    )
    return {"rgb": rendered[..., :3], "normal": rendered[..., 3:6], "depth": rendered[..., 6],
            "alpha": alphas[..., 0]}
