"""What later stages render from a mesh: masks, world positions, normals and the view.normal sign.

All built from ``rasterize`` / ``interpolate`` / ``antialias``, so all differentiable w.r.t. vertex positions.
Pass one ``Raster`` (and one ``MeshTopology``) to several helpers to rasterize once per step.
"""

from __future__ import annotations

import numpy as np
import torch

from pipeline.render import _mesh_kernels
from pipeline.render.antialias import MeshTopology, antialias
from pipeline.render.cameras import Cameras
from pipeline.render.mesh_raster import Raster, interpolate, rasterize


def face_normals(verts: torch.Tensor, faces: torch.Tensor) -> torch.Tensor:
    """``[F, 3]`` (or ``[B, F, 3]``) unnormalised face normals, length = twice the triangle area."""
    tri = verts[..., faces.long(), :]  # [..., F, 3, 3]
    return torch.linalg.cross(tri[..., 1, :] - tri[..., 0, :], tri[..., 2, :] - tri[..., 0, :])


class _VertexNormals(torch.autograd.Function):
    """``vertex_normals`` in numba (``_mesh_kernels``) for ``[B, V, 3]`` CPU tensors."""

    @staticmethod
    def forward(ctx, verts, faces):
        v = verts.detach().contiguous().numpy()
        f = faces.numpy()
        summed, out = np.empty_like(v), np.empty_like(v)
        _mesh_kernels.vertex_normals_forward(v, f, summed, out)
        ctx.kernel_arrays = (v, f, summed, out)
        return torch.from_numpy(out)

    @staticmethod
    def backward(ctx, grad_out):
        v, f, summed, out = ctx.kernel_arrays
        grad = grad_out.detach().to(torch.from_numpy(v[:0]).dtype).contiguous().numpy()
        grad_verts = np.zeros_like(v)
        _mesh_kernels.vertex_normals_backward(v, f, summed, out, grad, grad_verts)
        return torch.from_numpy(grad_verts), None


def vertex_normals(verts: torch.Tensor, faces: torch.Tensor) -> torch.Tensor:
    """``[V, 3]`` (or ``[B, V, 3]``) area-weighted unit vertex normals (right-hand rule on the faces' corners).

    Differentiable; CPU tensors go through a numba kernel, others through the torch twin ``vertex_normals_torch``.
    """
    if verts.device.type != "cpu" or verts.ndim not in (2, 3):
        return vertex_normals_torch(verts, faces)
    batched = verts if verts.ndim == 3 else verts[None]
    normals = _VertexNormals.apply(batched, faces.long().contiguous())
    return normals if verts.ndim == 3 else normals[0]


def vertex_normals_torch(verts: torch.Tensor, faces: torch.Tensor) -> torch.Tensor:
    """Pure-torch twin of ``vertex_normals`` (same arguments and result; autograd backward)."""
    per_face = face_normals(verts, faces)
    normals = torch.zeros_like(verts)
    index = faces.long().reshape(-1)
    repeated = per_face.unsqueeze(-2).expand(*per_face.shape[:-1], 3, 3).reshape(*per_face.shape[:-2], -1, 3)
    normals = normals.index_add(-2, index, repeated)
    return torch.nn.functional.normalize(normals, dim=-1, eps=1e-12)


def render_mask(
    verts_world: torch.Tensor,
    faces: torch.Tensor,
    cameras: Cameras,
    *,
    raster: Raster | None = None,
    topology: MeshTopology | None = None,
) -> torch.Tensor:
    """``[B, H, W]`` silhouette in [0, 1], with gradients w.r.t. ``verts_world [V, 3]`` from antialiasing."""
    raster = rasterize(verts_world, faces, cameras=cameras) if raster is None else raster
    coverage = raster.coverage[..., None]
    return antialias(coverage, raster, topology=topology)[..., 0]


def render_positions(verts_world: torch.Tensor, faces: torch.Tensor, cameras: Cameras, *,
                     raster: Raster | None = None) -> torch.Tensor:
    """``[B, H, W, 3]`` world position of the surface seen at each pixel (zeros on background)."""
    raster = rasterize(verts_world, faces, cameras=cameras) if raster is None else raster
    return interpolate(verts_world, raster)


def render_normals(verts_world: torch.Tensor, faces: torch.Tensor, cameras: Cameras, *,
                   raster: Raster | None = None, normals: torch.Tensor | None = None) -> torch.Tensor:
    """``[B, H, W, 3]`` unit world-space interpolated vertex normals (zeros on background).

    ``normals [V, 3]`` defaults to ``vertex_normals(verts_world, faces)``; not flipped towards the camera.
    """
    raster = rasterize(verts_world, faces, cameras=cameras) if raster is None else raster
    normals = vertex_normals(verts_world, faces) if normals is None else normals
    pixel_normals = interpolate(normals, raster)
    return torch.nn.functional.normalize(pixel_normals, dim=-1, eps=1e-12)


def view_dot_normal(verts_world: torch.Tensor, faces: torch.Tensor, cameras: Cameras, *,
                    raster: Raster | None = None, normals: torch.Tensor | None = None) -> torch.Tensor:
    """``[B, H, W]`` ``n . (x - c) / |x - c|`` per pixel (0 on background).

    Positive where the camera sees the surface's back side: the paper's hole mask (eq. 5) is this > 0.
    """
    raster = rasterize(verts_world, faces, cameras=cameras) if raster is None else raster
    positions = render_positions(verts_world, faces, cameras, raster=raster)
    pixel_normals = render_normals(verts_world, faces, cameras, raster=raster, normals=normals)
    to_surface = positions - cameras.centers.to(positions.dtype)[:, None, None, :]
    view_dirs = torch.nn.functional.normalize(to_surface, dim=-1, eps=1e-12)
    return (pixel_normals * view_dirs).sum(-1) * raster.coverage
