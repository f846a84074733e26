"""Mesh rasterization split as nvdiffrast splits it: ``rasterize`` then ``interpolate`` (then ``antialias``).

``rasterize`` finds the front triangle per pixel centre with a numba z-buffer (not differentiable: a pixel's
triangle changes in jumps), then computes perspective-correct barycentrics of that pixel centre in torch from
the clip-space vertices, so everything interpolated from them is differentiable with respect to vertex
positions as well as attributes. Silhouette (coverage) gradients come from ``antialias``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
import torch

from pipeline.errors import InvalidInput
from pipeline.render import _mesh_kernels, _zbuffer
from pipeline.render._threads import run_chunks
from pipeline.render.backends import resolve_backend
from pipeline.render.cameras import Cameras


@dataclass(eq=False)
class Raster:
    """What ``rasterize`` found, per pixel of ``B`` views of ``H x W``.

    Attributes:
        face_id: ``[B, H, W]`` int64 triangle index, -1 for background.
        verts_clip: ``[B, V, 4]`` the clip-space vertices it was rasterized from.
        faces: ``[F, 3]`` int64 triangles.
        fg_index: ``[P]`` flat indices (into ``B*H*W``) of covered pixels.
        fg_face: ``[P]`` triangle index of each covered pixel.
        fg_bary: ``[P, 3]`` perspective-correct barycentrics of those pixel centres (differentiable).
        native: the backend's own raster output (nvdiffrast's ``rast``) or None on CPU.
        silhouette_pairs: ``antialias``'s pixel pairs for this raster, by topology (filled on first use).
    """

    face_id: torch.Tensor
    verts_clip: torch.Tensor
    faces: torch.Tensor
    fg_index: torch.Tensor
    fg_face: torch.Tensor
    fg_bary: torch.Tensor
    native: Any = field(default=None, repr=False)
    silhouette_pairs: dict[int, Any] = field(default_factory=dict, repr=False)

    @property
    def shape(self) -> tuple[int, int, int]:
        """``(B, H, W)``."""
        b, h, w = self.face_id.shape
        return int(b), int(h), int(w)

    @property
    def coverage(self) -> torch.Tensor:
        """``[B, H, W]`` float hard mask (1 where a triangle covers the pixel centre); no gradients."""
        return (self.face_id >= 0).to(self.verts_clip.dtype)

    @cached_property
    def fg_view(self) -> torch.Tensor:
        """``[P]`` view index of each covered pixel."""
        _, h, w = self.shape
        return torch.div(self.fg_index, h * w, rounding_mode="floor")

    @cached_property
    def bary(self) -> torch.Tensor:
        """``[B, H, W, 3]`` barycentrics (zeros on background), differentiable w.r.t. ``verts_clip``."""
        return _scatter_to_image(self.fg_bary, self.fg_index, self.shape)

    @cached_property
    def depth(self) -> torch.Tensor:
        """``[B, H, W]`` camera-space depth in metres (clip ``w``), 0 on background; differentiable."""
        return interpolate(self.verts_clip[..., 3:4], self)[..., 0]


def _scatter_to_image(values: torch.Tensor, flat_index: torch.Tensor, shape: tuple[int, int, int]) -> torch.Tensor:
    b, h, w = shape
    image = values.new_zeros((b * h * w,) + tuple(values.shape[1:]))
    return image.index_put((flat_index,), values).reshape((b, h, w) + tuple(values.shape[1:]))


def _check_faces(faces: torch.Tensor, n_verts: int) -> torch.Tensor:
    if faces.ndim != 2 or faces.shape[1] != 3 or faces.dtype.is_floating_point:
        raise InvalidInput(f"faces: expected an integer [F, 3] tensor, got {faces.dtype} {list(faces.shape)}",
                           field="faces")
    if faces.numel() and (int(faces.min()) < 0 or int(faces.max()) >= n_verts):
        raise InvalidInput(f"faces: vertex indices must lie in [0, {n_verts}), got [{int(faces.min())}, "
                           f"{int(faces.max())}]", field="faces")
    return faces.long()


def _clip_vertices(verts: torch.Tensor, cameras: Cameras | None) -> torch.Tensor:
    if cameras is None:
        if verts.ndim != 3 or verts.shape[-1] != 4:
            raise InvalidInput(f"verts: expected clip coordinates [B, V, 4] (or world [V, 3] with cameras), "
                               f"got {list(verts.shape)}", field="verts")
        return verts
    if verts.shape[-1] != 3 or verts.ndim not in (2, 3):
        raise InvalidInput(f"verts: expected world positions [V, 3] or [B, V, 3], got {list(verts.shape)}",
                           field="verts")
    if verts.ndim == 3 and verts.shape[0] != len(cameras):
        raise InvalidInput(f"verts: batch {verts.shape[0]} does not match {len(cameras)} cameras", field="verts")
    return cameras.to_clip(verts)


class _Barycentrics(torch.autograd.Function):
    """``perspective_barycentrics`` in numba (``_mesh_kernels``), differentiable w.r.t. ``verts_clip``."""

    @staticmethod
    def forward(ctx, verts_clip, faces, fg_index, fg_face, height, width):
        clip = verts_clip.detach().contiguous().numpy()
        index = (faces.numpy(), fg_index.numpy(), fg_face.numpy())
        out = np.empty((len(index[1]), 3), dtype=clip.dtype)
        _mesh_kernels.barycentrics_forward(clip, *index, height, width, out)
        ctx.kernel_inputs = (clip, index, height, width)
        return torch.from_numpy(out)

    @staticmethod
    def backward(ctx, grad_bary):
        clip, index, height, width = ctx.kernel_inputs
        grad_clip = np.zeros_like(clip)
        grad = grad_bary.detach().to(torch.from_numpy(clip[:0]).dtype).contiguous().numpy()
        _mesh_kernels.barycentrics_backward(clip, *index, height, width, grad, grad_clip)
        return torch.from_numpy(grad_clip), None, None, None, None, None


class _Interpolate(torch.autograd.Function):
    """``interpolate`` in numba (``_mesh_kernels``): one pass forward, one scatter pass backward."""

    @staticmethod
    def forward(ctx, table, bary, corners, fg_index, n_pixels):
        table_np = table.detach().contiguous().numpy()
        bary_np = bary.detach().contiguous().numpy()
        index = (corners.numpy(), fg_index.numpy())
        out = np.zeros((n_pixels, table_np.shape[1]), dtype=table_np.dtype)
        _mesh_kernels.interpolate_forward(table_np, bary_np, *index, out)
        ctx.kernel_inputs = (table_np, bary_np, index)
        return torch.from_numpy(out)

    @staticmethod
    def backward(ctx, grad_image):
        table, bary, index = ctx.kernel_inputs
        want_table, want_bary = ctx.needs_input_grad[0], ctx.needs_input_grad[1]
        grad = grad_image.detach().to(torch.from_numpy(table[:0]).dtype).contiguous().numpy()
        grad_table = np.zeros_like(table) if want_table else np.zeros((0, table.shape[1]), dtype=table.dtype)
        grad_bary = np.zeros_like(bary) if want_bary else np.zeros((0, 3), dtype=bary.dtype)
        _mesh_kernels.interpolate_backward(table, bary, *index, grad, grad_table, grad_bary, want_table, want_bary)
        return (torch.from_numpy(grad_table) if want_table else None,
                torch.from_numpy(grad_bary) if want_bary else None, None, None, None)


def perspective_barycentrics(
    verts_clip: torch.Tensor, faces: torch.Tensor, fg_index: torch.Tensor, fg_face: torch.Tensor, height: int,
    width: int,
) -> torch.Tensor:
    """``[P, 3]`` perspective-correct barycentrics of the pixel centres ``fg_index`` on triangles ``fg_face``.

    With clip columns ``c_k = (x_k, y_k, w_k)`` and the pixel's homogeneous NDC point ``q = (x_ndc, y_ndc, 1)``,
    the surface point satisfies ``sum_k b_k c_k = w q``, so ``b_k`` is proportional to ``(c_{k+1} x c_{k+2}) . q``.
    Differentiable w.r.t. ``verts_clip [B, V, 4]``; CPU tensors go through a numba kernel, others through the
    torch twin ``perspective_barycentrics_torch``.
    """
    if verts_clip.device.type != "cpu":
        return perspective_barycentrics_torch(verts_clip, faces, fg_index, fg_face, height, width)
    return _Barycentrics.apply(verts_clip, faces.long().contiguous(), fg_index.contiguous(), fg_face.contiguous(),
                               int(height), int(width))


def perspective_barycentrics_torch(
    verts_clip: torch.Tensor, faces: torch.Tensor, fg_index: torch.Tensor, fg_face: torch.Tensor, height: int,
    width: int,
) -> torch.Tensor:
    """Pure-torch twin of ``perspective_barycentrics`` (same arguments and result; autograd backward)."""
    view = torch.div(fg_index, height * width, rounding_mode="floor")
    pix = fg_index - view * (height * width)
    row = torch.div(pix, width, rounding_mode="floor")
    col = pix - row * width
    dtype = verts_clip.dtype
    q = torch.stack([(2.0 * col.to(dtype) + 1.0) / width - 1.0, (2.0 * row.to(dtype) + 1.0) / height - 1.0,
                     torch.ones_like(col, dtype=dtype)], dim=-1)
    tri = faces[fg_face]
    # index_select, not advanced indexing: its backward is an index_add, far cheaper on CPU than index_put.
    n_verts = verts_clip.shape[1]
    corner_rows = (view[:, None] * n_verts + tri).reshape(-1)
    xyw = verts_clip[..., (0, 1, 3)].reshape(-1, 3)
    corners = torch.index_select(xyw, 0, corner_rows).reshape(-1, 3, 3)  # [P, 3 corners, (x, y, w)]
    c0, c1, c2 = corners.unbind(1)
    weights = torch.stack([
        (torch.linalg.cross(c1, c2) * q).sum(-1),
        (torch.linalg.cross(c2, c0) * q).sum(-1),
        (torch.linalg.cross(c0, c1) * q).sum(-1),
    ], dim=-1)
    return weights / weights.sum(-1, keepdim=True)


def rasterize(
    verts: torch.Tensor | tuple[torch.Tensor, Cameras],
    faces: torch.Tensor,
    height: int | None = None,
    width: int | None = None,
    *,
    cameras: Cameras | None = None,
    backend: str | None = None,
) -> Raster:
    """Rasterize triangles (two-sided, nearest wins) into ``B`` views.

    Args:
        verts: clip coordinates ``[B, V, 4]`` (then ``height``/``width`` are required), or world positions
            ``[V, 3]`` / ``[B, V, 3]`` with ``cameras`` (or a ``(verts_world, cameras)`` pair).
        faces: ``[F, 3]`` integer triangles.
        backend: ``"cpu"``, ``"cuda"`` (nvdiffrast) or None (by the tensors' device).
    Returns:
        A ``Raster``; triangles with a vertex behind the near plane are not drawn.
    """
    if isinstance(verts, tuple):
        verts, cameras = verts
    if cameras is not None:
        height, width = cameras.height, cameras.width
    if height is None or width is None or int(height) < 1 or int(width) < 1:
        raise InvalidInput(f"size: expected positive height and width, got {height}x{width}", field="size")
    height, width = int(height), int(width)
    verts_clip = _clip_vertices(verts, cameras)
    faces = _check_faces(faces, verts_clip.shape[1])
    if resolve_backend(backend, verts_clip.device) == "cuda":
        from pipeline.render import _cuda

        return _cuda.rasterize(verts_clip, faces, height, width)
    with torch.no_grad():
        clip = verts_clip.detach().float()
        w = clip[..., 3]
        valid = (w > 1e-8) & (clip[..., 2] >= -w)
        safe_w = torch.where(valid, w, torch.ones_like(w))
        screen = torch.stack([(clip[..., 0] / safe_w + 1.0) * (0.5 * width),
                              (clip[..., 1] / safe_w + 1.0) * (0.5 * height)], dim=-1)
        face_id_np = np.full((verts_clip.shape[0], height, width), -1, dtype=np.int32)
        screen_np, ndc_z_np = screen.cpu().numpy(), (clip[..., 2] / safe_w).cpu().numpy()
        valid_np, faces_np = valid.cpu().numpy(), faces.cpu().numpy().astype(np.int32)
        run_chunks(lambda start, stop: _zbuffer.zbuffer_faces(screen_np, ndc_z_np, valid_np, faces_np,
                                                              face_id_np, start, stop), len(face_id_np))
    face_id = torch.from_numpy(face_id_np).long().to(verts_clip.device)
    fg_index = torch.nonzero(face_id.reshape(-1) >= 0).squeeze(1)
    fg_face = face_id.reshape(-1)[fg_index]
    fg_bary = perspective_barycentrics(verts_clip, faces, fg_index, fg_face, height, width)
    return Raster(face_id=face_id, verts_clip=verts_clip, faces=faces, fg_index=fg_index, fg_face=fg_face,
                  fg_bary=fg_bary)


def interpolate(attr: torch.Tensor, raster: Raster, faces: torch.Tensor | None = None) -> torch.Tensor:
    """Interpolate a vertex attribute at every pixel: ``[V, C]`` or ``[B, V, C]`` -> ``[B, H, W, C]``.

    Zeros on background. Differentiable w.r.t. ``attr`` and (through the barycentrics) the vertex positions.
    ``faces`` defaults to the raster's triangles.
    """
    faces = raster.faces if faces is None else faces.long()
    n_verts = raster.verts_clip.shape[1]
    if attr.ndim not in (2, 3) or attr.shape[-2] != n_verts:
        raise InvalidInput(f"attr: expected [V, C] or [B, V, C] with V = {n_verts}, got {list(attr.shape)}",
                           field="attr")
    if attr.ndim == 3 and attr.shape[0] != raster.shape[0]:
        raise InvalidInput(f"attr: batch {attr.shape[0]} does not match {raster.shape[0]} views", field="attr")
    if raster.native is not None:
        from pipeline.render import _cuda

        return _cuda.interpolate(attr, raster, faces)
    if attr.device.type != "cpu":
        return interpolate_torch(attr, raster, faces)
    corners = faces[raster.fg_face]  # [P, 3]
    if attr.ndim == 3:
        corners = raster.fg_view[:, None] * n_verts + corners
    b, h, w = raster.shape
    table = attr.reshape(-1, attr.shape[-1])
    image = _Interpolate.apply(table, raster.fg_bary.to(attr.dtype), corners.contiguous(),
                               raster.fg_index.contiguous(), b * h * w)
    return image.reshape(b, h, w, attr.shape[-1])


def interpolate_torch(attr: torch.Tensor, raster: Raster, faces: torch.Tensor | None = None) -> torch.Tensor:
    """Pure-torch twin of ``interpolate`` (CPU raster; same arguments and result; autograd backward)."""
    faces = raster.faces if faces is None else faces.long()
    n_verts = raster.verts_clip.shape[1]
    tri = faces[raster.fg_face]  # [P, 3]
    if attr.ndim == 3:
        tri = raster.fg_view[:, None] * n_verts + tri
    table = attr.reshape(-1, attr.shape[-1])
    corner_values = torch.index_select(table, 0, tri.reshape(-1)).reshape(-1, 3, attr.shape[-1])  # [P, 3, C]
    values = (raster.fg_bary.to(attr.dtype)[..., None] * corner_values).sum(1)
    return _scatter_to_image(values, raster.fg_index, raster.shape)
