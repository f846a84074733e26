"""Differentiable 3D Gaussian splatting: ``render_gaussians`` (numba tiles) and its pure-torch twin.

Both share ``gaussian_project`` (torch) and differ only in compositing: the kernel walks per-tile lists with
early termination and a hand-written backward; ``render_gaussians_reference`` evaluates every Gaussian near a
band of rows densely and lets autograd do the rest. Paper sec. 3.2: ``C_p = sum_i p_i alpha_i prod_{j<i}(1-alpha_j)``.
"""

from __future__ import annotations

import numpy as np
import torch
from torch.utils.checkpoint import checkpoint

from pipeline.errors import InvalidInput
from pipeline.render import _gs_kernels as k
from pipeline.render import _gs_project_kernels as pk
from pipeline.render._threads import run_chunks
from pipeline.render.backends import resolve_backend
from pipeline.render.cameras import Cameras
from pipeline.render.gaussian_project import (
    ProjectedGaussians, facing_normals, filter_compensation, filter_px2, project_gaussians, sh_to_rgb,
)

# Channels composited per pixel: RGB, camera depth, normal.
_RGB, _DEPTH, _NORMAL = slice(0, 3), 3, slice(4, 7)
# Gaussians per thread: below twice this the projection stays on one thread (~1.6 ms for 12k, where a second
# thread measured no faster).
_PROJECT_CHUNK = 16384


def _check_inputs(means, quats, scales, opacities, colors) -> None:
    n = means.shape[0] if means.ndim == 2 else -1
    expected = {"means": (means, (n, 3)), "quats": (quats, (n, 4)), "scales": (scales, (n, 3)),
                "opacities": (opacities, (n,))}
    for name, (tensor, shape) in expected.items():
        if tuple(tensor.shape) != shape or n < 0:
            raise InvalidInput(f"{name}: expected {list(shape) if n >= 0 else '[N, 3]'}, got {list(tensor.shape)}",
                               field=name)
    if not (colors.shape == (n, 3) or (colors.ndim == 3 and colors.shape[0] == n and colors.shape[2] == 3)):
        raise InvalidInput(f"colors: expected [{n}, 3] RGB or [{n}, K, 3] SH coefficients, got {list(colors.shape)}",
                           field="colors")
    if colors.ndim == 3 and colors.shape[1] not in (1, 4, 9, 16):
        raise InvalidInput(f"colors: expected K in 1, 4, 9, 16 SH coefficients, got {colors.shape[1]}", field="colors")


def _background(background, dtype, device) -> torch.Tensor:
    bg = torch.as_tensor(background, dtype=dtype, device=device)
    if bg.shape != (3,):
        raise InvalidInput(f"background: expected an RGB triple, got shape {list(bg.shape)}", field="background")
    return bg


def _per_view_features(means, quats, scales, colors, cameras, projected: ProjectedGaussians) -> torch.Tensor:
    """``[B, N, 7]``: RGB, camera depth, camera-facing normal of each Gaussian in each view."""
    rgb = sh_to_rgb(colors, means, cameras) if colors.ndim == 3 else colors[None].expand(len(cameras), -1, -1)
    normals = facing_normals(means, quats, scales, cameras)
    return torch.cat([rgb, projected.depths[..., None], normals], dim=-1)


def _outputs(features_img: torch.Tensor, transmittance: torch.Tensor, bg: torch.Tensor) -> dict[str, torch.Tensor]:
    alpha = 1.0 - transmittance
    depth = features_img[..., _DEPTH] / alpha.clamp(min=1e-6) * (alpha > 1e-6)
    return {
        "rgb": features_img[..., _RGB] + transmittance[..., None] * bg,
        "alpha": alpha,
        "depth": depth,
        "normal": features_img[..., _NORMAL],
    }


class _TileComposite(torch.autograd.Function):
    """Front-to-back compositing of flattened per-view Gaussians; see ``_gs_kernels``."""

    @staticmethod
    def forward(ctx, means2d, conics, opacities, features, radii, order, shape):
        n_views, n_per_view, height, width = shape
        tiles_x, tiles_y = -(-width // k.TILE_PX), -(-height // k.TILE_PX)
        arrays = [t.detach().cpu().contiguous().numpy() for t in (means2d, conics, opacities, features)]
        m2d, con, opa, feat = arrays
        extents = k.pixel_extents(con, opa, radii.cpu().numpy())
        tile_start, entries = k.bin_gaussians(m2d, extents, order.cpu().numpy(), n_views, n_per_view, tiles_x,
                                              tiles_y)
        geometry, packed = k.pack_entries(m2d, con, opa, feat, extents, entries)
        dtype = feat.dtype
        out_features = np.empty((n_views, height, width, feat.shape[1]), dtype=dtype)
        out_trans = np.empty((n_views, height, width), dtype=dtype)
        out_last = np.empty((n_views, height, width), dtype=np.int64)
        # A tile's cost grows with its list: split the tiles between threads by entries, not by count.
        tile_cost = np.diff(tile_start) + 1
        constants = k.kernel_constants(dtype, height, width)
        run_chunks(lambda begin, end: k.composite_forward(
            geometry, packed, tile_start, tiles_x, tiles_y, height, width, constants, out_features, out_trans,
            out_last, begin, end), len(tile_cost), min_chunk=4, weights=tile_cost)
        ctx.kernel_inputs = (geometry, packed, tile_start, entries, tiles_x, tiles_y, height, width, tile_cost,
                             constants)
        ctx.n_gaussians = len(m2d)
        ctx.kernel_outputs = (out_trans, out_last)
        ctx.device = means2d.device
        return torch.from_numpy(out_features).to(means2d.device), torch.from_numpy(out_trans).to(means2d.device)

    @staticmethod
    def backward(ctx, grad_features_img, grad_trans_img):
        geometry, packed, tile_start, entries, tiles_x, tiles_y, height, width, tile_cost, constants = ctx.kernel_inputs
        out_trans, out_last = ctx.kernel_outputs
        dtype = torch.from_numpy(packed[:0]).dtype
        grad_f = grad_features_img.detach().cpu().to(dtype).contiguous().numpy()
        grad_t = grad_trans_img.detach().cpu().to(dtype).contiguous().numpy()
        n_channels = packed.shape[1]
        grad_entries = np.zeros((len(entries), 6 + n_channels), dtype=packed.dtype)
        run_chunks(lambda begin, end: k.composite_backward(
            geometry, packed, tile_start, tiles_x, tiles_y, height, width, constants, out_trans, out_last,
            grad_f, grad_t, grad_entries, begin, end), len(tile_cost), min_chunk=4, weights=tile_cost)
        per_gaussian = torch.from_numpy(k.sum_entries(grad_entries, entries, ctx.n_gaussians))
        per_gaussian = per_gaussian.to(device=ctx.device, dtype=grad_features_img.dtype)
        return (per_gaussian[:, 0:2], per_gaussian[:, 2:5], per_gaussian[:, 5], per_gaussian[:, 6:], None, None,
                None)


class _Project(torch.autograd.Function):
    """3D Gaussians -> per-view ``means2d``, ``conics``, ``features`` (RGB, depth, normal), ``radii`` and the
    near-to-far ``order``, in numba (``_gs_project_kernels``); the torch twin is ``project_gaussians``."""

    @staticmethod
    def forward(ctx, means, quats, scales, rgb, cameras: Cameras, dilation_px2: float):
        dtype = means.dtype
        m, q, s = (t.detach().cpu().contiguous().numpy() for t in (means, quats, scales))
        rgb_np = rgb.detach().cpu().numpy()  # [B, N, 3], often a broadcast view: read in place
        w2c = cameras.world_to_cam.detach().cpu().to(dtype).contiguous().numpy()
        intrinsics = torch.stack([cameras.fx, cameras.fy, cameras.cx, cameras.cy], dim=-1).detach().cpu()
        intrinsics = intrinsics.to(dtype).contiguous().numpy()
        centers = cameras.centers.detach().cpu().to(dtype).contiguous().numpy()
        n_views, n = len(cameras), len(m)
        np_dtype = m.dtype
        means2d = np.empty((n_views, n, 2), dtype=np_dtype)
        conics = np.empty((n_views, n, 3), dtype=np_dtype)
        features = np.empty((n_views, n, 7), dtype=np_dtype)
        radii = np.empty((n_views, n), dtype=np.int64)
        depth_key = np.empty((n_views, n), dtype=np_dtype)
        size = (cameras.width, cameras.height)
        run_chunks(lambda begin, end: pk.project_forward(
            m, q, s, rgb_np, w2c, intrinsics, centers, size[0], size[1], cameras.near_m, dilation_px2, means2d, conics,
            features, radii, depth_key, begin, end), n, min_chunk=_PROJECT_CHUNK)
        order = np.argsort(depth_key, axis=1, kind="stable")
        ctx.kernel_inputs = (m, q, s, w2c, intrinsics, centers, size, dilation_px2, radii)
        ctx.device = means.device
        radii_t, order_t = torch.from_numpy(radii).to(means.device), torch.from_numpy(order).to(means.device)
        ctx.mark_non_differentiable(radii_t, order_t)
        return (torch.from_numpy(means2d).to(means.device), torch.from_numpy(conics).to(means.device),
                torch.from_numpy(features).to(means.device), radii_t, order_t)

    @staticmethod
    def backward(ctx, grad_means2d, grad_conics, grad_features, _grad_radii, _grad_order):
        m, q, s, w2c, intrinsics, centers, size, dilation_px2, radii = ctx.kernel_inputs
        n_views, n = radii.shape
        dtype = torch.from_numpy(m[:0]).dtype

        def as_array(grad, channels):
            if grad is None:
                return np.zeros((n_views, n, channels), dtype=m.dtype)
            return grad.detach().cpu().to(dtype).contiguous().numpy()

        g_m2d, g_con, g_feat = as_array(grad_means2d, 2), as_array(grad_conics, 3), as_array(grad_features, 7)
        grad_means = np.zeros_like(m)
        grad_quats = np.zeros_like(q)
        grad_scales = np.zeros_like(s)
        run_chunks(lambda begin, end: pk.project_backward(
            m, q, s, w2c, intrinsics, centers, size[0], size[1], dilation_px2, radii, g_m2d, g_con, g_feat, grad_means,
            grad_quats, grad_scales, begin, end), n, min_chunk=_PROJECT_CHUNK)
        grad_rgb = None if grad_features is None else grad_features[..., _RGB]
        return (torch.from_numpy(grad_means).to(ctx.device), torch.from_numpy(grad_quats).to(ctx.device),
                torch.from_numpy(grad_scales).to(ctx.device), grad_rgb, None, None)


def _prepare(means, quats, scales, opacities, colors, cameras, rasterize_mode: str = "antialiased"):
    _check_inputs(means, quats, scales, opacities, colors)
    projected = project_gaussians(means, quats, scales, cameras, rasterize_mode)
    features = _per_view_features(means, quats, scales, colors, cameras, projected)
    return projected, features


def render_gaussians(
    means: torch.Tensor,
    quats: torch.Tensor,
    scales: torch.Tensor,
    opacities: torch.Tensor,
    colors: torch.Tensor,
    cameras: Cameras,
    background: tuple[float, float, float] | torch.Tensor = (0.0, 0.0, 0.0),
    *,
    backend: str | None = None,
    rasterize_mode: str = "antialiased",
) -> dict[str, torch.Tensor]:
    """Render ``N`` 3D Gaussians into every camera, differentiably w.r.t. all their parameters.

    Args:
        means: ``[N, 3]`` centres (metres); quats: ``[N, 4]`` w-x-y-z rotations; scales: ``[N, 3]`` linear
            standard deviations (metres); opacities: ``[N]`` in [0, 1].
        colors: ``[N, 3]`` RGB, or ``[N, K, 3]`` SH coefficients (K = 1, 4, 9, 16; 3DGS convention).
        background: RGB behind the Gaussians.
        rasterize_mode: "antialiased" (a 1/16 px^2 pixel filter with its opacity compensated, what this project's
            Gaussians are trained with) or "classic" (3DGS's 0.3 px^2, for Gaussians trained by the reference).
    Returns:
        ``rgb [B, H, W, 3]``, ``alpha [B, H, W]``, ``depth [B, H, W]`` (expected camera z of the visible
        Gaussians, 0 where alpha ~ 0) and ``normal [B, H, W, 3]`` (alpha-weighted sum of each Gaussian's
        shortest axis, turned to face the camera; world frame; length <= alpha).
    """
    bg = _background(background, means.dtype, means.device)
    if resolve_backend(backend, means.device, kind="gaussians") == "cuda":
        from pipeline.render import _cuda

        _check_inputs(means, quats, scales, opacities, colors)
        rgb = sh_to_rgb(colors, means, cameras) if colors.ndim == 3 else colors
        return _cuda.render_gaussians(means, quats, scales, opacities, rgb, cameras, bg, cameras.near_m,
                                      rasterize_mode)
    _check_inputs(means, quats, scales, opacities, colors)
    dilation_px2 = filter_px2(rasterize_mode)
    n_views, n = len(cameras), means.shape[0]
    rgb = sh_to_rgb(colors, means, cameras) if colors.ndim == 3 else colors[None].expand(n_views, -1, -1)
    means2d, conics, features, radii, order = _Project.apply(means, quats, scales, rgb, cameras, dilation_px2)
    view_opacities = opacities[None] * filter_compensation(conics, rasterize_mode)  # [B, N]
    features_img, transmittance = _TileComposite.apply(
        means2d.reshape(-1, 2), conics.reshape(-1, 3), view_opacities.reshape(-1),
        features.reshape(n_views * n, features.shape[-1]), radii.reshape(-1), order,
        (n_views, n, cameras.height, cameras.width),
    )
    return _outputs(features_img, transmittance, bg)


def _composite_band(means2d, conics, opacities, features, row0: int, row1: int, width: int):
    """Dense compositing of rows ``[row0, row1)`` over Gaussians already sorted near to far."""
    ys = torch.arange(row0, row1, dtype=means2d.dtype, device=means2d.device) + 0.5
    xs = torch.arange(width, dtype=means2d.dtype, device=means2d.device) + 0.5
    py, px = torch.meshgrid(ys, xs, indexing="ij")
    dx = px.reshape(-1, 1) - means2d[None, :, 0]  # [P, K]
    dy = py.reshape(-1, 1) - means2d[None, :, 1]
    power = -0.5 * (conics[:, 0] * dx * dx + conics[:, 2] * dy * dy) - conics[:, 1] * dx * dy
    alpha = torch.clamp(opacities * torch.exp(power), max=k.ALPHA_MAX)
    keep = (power <= 0) & (power >= k.POWER_MIN) & (alpha >= k.ALPHA_MIN)
    alpha = torch.where(keep, alpha, torch.zeros_like(alpha))
    after = torch.cumprod(1.0 - alpha, dim=1)
    # Early termination: a Gaussian counts only if the transmittance after it stays >= T_MIN.
    alpha = torch.where(after >= k.T_MIN, alpha, torch.zeros_like(alpha))
    after = torch.cumprod(1.0 - alpha, dim=1)
    before = torch.cat([torch.ones_like(after[:, :1]), after[:, :-1]], dim=1)
    weights = alpha * before
    if after.shape[1] == 0:  # no Gaussian reaches this band
        return weights @ features, torch.ones(after.shape[0], dtype=after.dtype, device=after.device)
    return weights @ features, after[:, -1]


def render_gaussians_reference(
    means: torch.Tensor,
    quats: torch.Tensor,
    scales: torch.Tensor,
    opacities: torch.Tensor,
    colors: torch.Tensor,
    cameras: Cameras,
    background: tuple[float, float, float] | torch.Tensor = (0.0, 0.0, 0.0),
    *,
    band_rows: int = 16,
    rasterize_mode: str = "antialiased",
) -> dict[str, torch.Tensor]:
    """Pure-torch twin of ``render_gaussians`` (same signature and outputs), for tests and as a baseline.

    Each band of ``band_rows`` rows composites, densely, every Gaussian whose bounding circle reaches it;
    bands are checkpointed so memory stays at one band's worth. Exact up to float rounding.
    """
    bg = _background(background, means.dtype, means.device)
    projected, features = _prepare(means, quats, scales, opacities, colors, cameras, rasterize_mode)
    height, width = cameras.height, cameras.width
    views_features, views_trans = [], []
    for b in range(len(cameras)):
        radii = projected.radii[b]
        order = torch.argsort(torch.where(radii > 0, projected.depths[b], torch.full_like(projected.depths[b],
                                                                                          np.inf)), stable=True)
        order = order[radii[order] > 0]
        m2d, con, feat = projected.means2d[b][order], projected.conics[b][order], features[b][order]
        opa = opacities[order] * filter_compensation(projected.conics[b][order], rasterize_mode)
        rad = radii[order].to(m2d.dtype)
        bands_f, bands_t = [], []
        for row0 in range(0, height, band_rows):
            row1 = min(row0 + band_rows, height)
            # A superset of the kernel's tile lists, by rows: every tile the 3-sigma square touches.
            tile_lo = torch.floor((m2d[:, 1] - rad) / k.TILE_PX) * k.TILE_PX
            tile_hi = (torch.floor((m2d[:, 1] + rad) / k.TILE_PX) + 1) * k.TILE_PX
            near = (tile_lo < row1) & (tile_hi > row0)
            x_lo = torch.floor((m2d[:, 0] - rad) / k.TILE_PX) * k.TILE_PX
            x_hi = (torch.floor((m2d[:, 0] + rad) / k.TILE_PX) + 1) * k.TILE_PX
            near &= (x_lo < width) & (x_hi > 0)
            args = (m2d[near], con[near], opa[near], feat[near])
            if torch.is_grad_enabled():
                band_f, band_t = checkpoint(_composite_band, *args, row0, row1, width, use_reentrant=False)
            else:
                band_f, band_t = _composite_band(*args, row0, row1, width)
            bands_f.append(band_f.reshape(row1 - row0, width, -1))
            bands_t.append(band_t.reshape(row1 - row0, width))
        views_features.append(torch.cat(bands_f))
        views_trans.append(torch.cat(bands_t))
    return _outputs(torch.stack(views_features), torch.stack(views_trans), bg)
