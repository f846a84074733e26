"""The renderers as they were before the kernel work of issue 5-7 (commit 9d0b624), kept only as a same-run baseline.

``python -m bench.render`` times each workload with the current ``pipeline.render`` and with this copy, so the
ratio is measured in one process on one machine state. Nothing in ``pipeline/`` imports this module.

Gaussians: torch projection / covariance / normals (``pipeline.render.gaussian_project``, autograd backward),
pixel-major tile compositing over 3-sigma squares (the kernels below, copied verbatim).
"""

from __future__ import annotations

import numpy as np
import torch
from numba import njit

from pipeline.render._threads import run_chunks
from pipeline.render.cameras import Cameras
from pipeline.render.gaussians import _background, _outputs, _prepare

TILE_PX = 16
ALPHA_MIN = 1.0 / 255.0
ALPHA_MAX = 0.99
T_MIN = 1e-4
POWER_MIN = -4.5  # -CUTOFF_SIGMA^2 / 2


@njit(cache=True, nogil=True)
def _tile_range(mean, radius, tiles):
    lo = int(np.floor((mean - radius) / TILE_PX))
    hi = int(np.floor((mean + radius) / TILE_PX))
    return max(lo, 0), min(hi, tiles - 1)


@njit(cache=True, nogil=True)
def bin_gaussians(means2d, radii, order, n_views, n_per_view, tiles_x, tiles_y):
    """Tile lists, each sorted near to far.

    Args:
        means2d: ``[B*N, 2]`` pixel means; radii: ``[B*N]`` int64 (0 = skip).
        order: ``[B, N]`` int64 per-view indices (into ``0..N``) sorted by depth.
    Returns:
        tile_start ``[B*T + 1]`` int64 and entries ``[M]`` int64 flattened Gaussian indices.
    """
    n_tiles = tiles_x * tiles_y
    counts = np.zeros(n_views * n_tiles + 1, dtype=np.int64)
    for g in range(n_views * n_per_view):
        r = radii[g]
        if r <= 0:
            continue
        x0, x1 = _tile_range(means2d[g, 0], r, tiles_x)
        y0, y1 = _tile_range(means2d[g, 1], r, tiles_y)
        if x0 > x1 or y0 > y1:
            continue
        base = (g // n_per_view) * n_tiles
        for ty in range(y0, y1 + 1):
            for tx in range(x0, x1 + 1):
                counts[base + ty * tiles_x + tx + 1] += 1
    tile_start = np.cumsum(counts)
    fill = tile_start[:-1].copy()
    entries = np.empty(tile_start[-1], dtype=np.int64)
    for b in range(n_views):
        base = b * n_tiles
        for k in range(n_per_view):
            g = b * n_per_view + order[b, k]
            r = radii[g]
            if r <= 0:
                continue
            x0, x1 = _tile_range(means2d[g, 0], r, tiles_x)
            y0, y1 = _tile_range(means2d[g, 1], r, tiles_y)
            for ty in range(y0, y1 + 1):
                for tx in range(x0, x1 + 1):
                    t = base + ty * tiles_x + tx
                    entries[fill[t]] = g
                    fill[t] += 1
    return tile_start, entries


@njit(cache=True, nogil=True)
def pack_entries(means2d, conics, opacities, features, entries):
    """Per tile-list entry, the Gaussian's ``(x, y, a, b, c, opacity)`` ``[M, 6]`` and features ``[M, C]``.

    Copied into tile order so the compositing loops stream through memory instead of gathering.
    """
    n = len(entries)
    geometry = np.empty((n, 6), dtype=features.dtype)
    packed_features = np.empty((n, features.shape[1]), dtype=features.dtype)
    for i in range(n):
        g = entries[i]
        geometry[i, 0] = means2d[g, 0]
        geometry[i, 1] = means2d[g, 1]
        geometry[i, 2] = conics[g, 0]
        geometry[i, 3] = conics[g, 1]
        geometry[i, 4] = conics[g, 2]
        geometry[i, 5] = opacities[g]
        for ch in range(features.shape[1]):
            packed_features[i, ch] = features[g, ch]
    return geometry, packed_features


@njit(cache=True, nogil=True, fastmath=True)
def composite_forward(geometry, features, tile_start, tiles_x, tiles_y, height, width,
                      out_features, out_transmittance, out_last, tile_begin, tile_end):
    """Composite tiles ``[tile_begin, tile_end)`` (global ids) into the ``[B, H, W, ...]`` outputs.

    ``geometry [M, 6]`` and ``features [M, C]`` are per tile-list entry (``pack_entries``).

    ``out_last[b, y, x]`` gets one past the tile-list position of the last Gaussian composited (for backward).
    """
    n_channels = features.shape[1]
    n_tiles = tiles_x * tiles_y
    acc = np.zeros(n_channels, dtype=features.dtype)
    for t in range(tile_begin, tile_end):
        b = t // n_tiles
        local = t - b * n_tiles
        ty, tx = local // tiles_x, local % tiles_x
        start, stop = tile_start[t], tile_start[t + 1]
        for row in range(ty * TILE_PX, min((ty + 1) * TILE_PX, height)):
            py = row + 0.5
            for col in range(tx * TILE_PX, min((tx + 1) * TILE_PX, width)):
                px = col + 0.5
                trans = 1.0
                last = start
                for ch in range(n_channels):
                    acc[ch] = 0.0
                for i in range(start, stop):
                    dx = px - geometry[i, 0]
                    dy = py - geometry[i, 1]
                    power = -0.5 * (geometry[i, 2] * dx * dx + geometry[i, 4] * dy * dy) - geometry[i, 3] * dx * dy
                    if power > 0.0 or power < POWER_MIN:
                        continue
                    alpha = min(ALPHA_MAX, geometry[i, 5] * np.exp(power))
                    if alpha < ALPHA_MIN:
                        continue
                    next_trans = trans * (1.0 - alpha)
                    if next_trans < T_MIN:
                        break
                    weight = alpha * trans
                    for ch in range(n_channels):
                        acc[ch] += weight * features[i, ch]
                    trans = next_trans
                    last = i + 1
                for ch in range(n_channels):
                    out_features[b, row, col, ch] = acc[ch]
                out_transmittance[b, row, col] = trans
                out_last[b, row, col] = last


@njit(cache=True, nogil=True, fastmath=True)
def composite_backward(geometry, features, tile_start, tiles_x, tiles_y, height, width,
                       out_transmittance, out_last, grad_features_img, grad_transmittance_img,
                       grad_entries, tile_begin, tile_end):
    """Gradients per tile-list entry, ``grad_entries [M, 6 + C]``: d mean2d (2), d conic (3), d opacity, d f.

    Entries belong to one tile, and a tile to one thread, so there are no write races; the caller sums the
    rows of each Gaussian.
    """
    n_channels = features.shape[1]
    n_tiles = tiles_x * tiles_y
    rec = np.zeros(n_channels, dtype=features.dtype)
    for t in range(tile_begin, tile_end):
        b = t // n_tiles
        local = t - b * n_tiles
        ty, tx = local // tiles_x, local % tiles_x
        start = tile_start[t]
        for row in range(ty * TILE_PX, min((ty + 1) * TILE_PX, height)):
            py = row + 0.5
            for col in range(tx * TILE_PX, min((tx + 1) * TILE_PX, width)):
                px = col + 0.5
                final_trans = out_transmittance[b, row, col]
                grad_final_trans = grad_transmittance_img[b, row, col]
                trans = final_trans  # transmittance after the Gaussian being visited
                for ch in range(n_channels):
                    rec[ch] = 0.0
                for i in range(out_last[b, row, col] - 1, start - 1, -1):
                    dx = px - geometry[i, 0]
                    dy = py - geometry[i, 1]
                    a, bb, c = geometry[i, 2], geometry[i, 3], geometry[i, 4]
                    power = -0.5 * (a * dx * dx + c * dy * dy) - bb * dx * dy
                    if power > 0.0 or power < POWER_MIN:
                        continue
                    gauss = np.exp(power)
                    raw_alpha = geometry[i, 5] * gauss
                    alpha = min(ALPHA_MAX, raw_alpha)
                    if alpha < ALPHA_MIN:
                        continue
                    one_minus = 1.0 - alpha
                    trans_before = trans / one_minus
                    weight = alpha * trans_before
                    grad_alpha = 0.0
                    for ch in range(n_channels):
                        grad_c = grad_features_img[b, row, col, ch]
                        grad_entries[i, 6 + ch] += weight * grad_c
                        grad_alpha += (features[i, ch] - rec[ch]) * trans_before * grad_c
                        rec[ch] = alpha * features[i, ch] + one_minus * rec[ch]
                    grad_alpha -= grad_final_trans * final_trans / one_minus
                    trans = trans_before
                    if raw_alpha >= ALPHA_MAX:
                        continue  # clamped: alpha does not move with this Gaussian's parameters
                    grad_entries[i, 5] += gauss * grad_alpha
                    grad_power = alpha * grad_alpha
                    grad_entries[i, 0] += grad_power * (a * dx + bb * dy)
                    grad_entries[i, 1] += grad_power * (c * dy + bb * dx)
                    grad_entries[i, 2] += grad_power * (-0.5 * dx * dx)
                    grad_entries[i, 3] += grad_power * (-dx * dy)
                    grad_entries[i, 4] += grad_power * (-0.5 * dy * dy)


class _TileComposite(torch.autograd.Function):
    """Front-to-back compositing of flattened per-view Gaussians; see ``_gs_kernels``."""

    @staticmethod
    def forward(ctx, means2d, conics, opacities, features, radii, order, shape):
        n_views, n_per_view, height, width = shape
        tiles_x, tiles_y = -(-width // TILE_PX), -(-height // TILE_PX)
        arrays = [t.detach().cpu().contiguous().numpy() for t in (means2d, conics, opacities, features)]
        m2d, con, opa, feat = arrays
        tile_start, entries = bin_gaussians(m2d, radii.cpu().numpy(), order.cpu().numpy(), n_views, n_per_view,
                                              tiles_x, tiles_y)
        geometry, packed = pack_entries(m2d, con, opa, feat, entries)
        dtype = feat.dtype
        out_features = np.zeros((n_views, height, width, feat.shape[1]), dtype=dtype)
        out_trans = np.ones((n_views, height, width), dtype=dtype)
        out_last = np.zeros((n_views, height, width), dtype=np.int64)
        run_chunks(lambda begin, end: composite_forward(
            geometry, packed, tile_start, tiles_x, tiles_y, height, width, out_features, out_trans,
            out_last, begin, end), n_views * tiles_x * tiles_y, min_chunk=4)
        ctx.kernel_inputs = (geometry, packed, tile_start, entries, tiles_x, tiles_y, height, width)
        ctx.n_gaussians = len(m2d)
        ctx.kernel_outputs = (out_trans, out_last)
        ctx.device = means2d.device
        return torch.from_numpy(out_features).to(means2d.device), torch.from_numpy(out_trans).to(means2d.device)

    @staticmethod
    def backward(ctx, grad_features_img, grad_trans_img):
        geometry, packed, tile_start, entries, tiles_x, tiles_y, height, width = ctx.kernel_inputs
        out_trans, out_last = ctx.kernel_outputs
        dtype = torch.from_numpy(packed[:0]).dtype
        grad_f = grad_features_img.detach().cpu().to(dtype).contiguous().numpy()
        grad_t = grad_trans_img.detach().cpu().to(dtype).contiguous().numpy()
        n_channels = packed.shape[1]
        grad_entries = np.zeros((len(entries), 6 + n_channels), dtype=packed.dtype)
        n_tiles = len(tile_start) - 1
        run_chunks(lambda begin, end: composite_backward(
            geometry, packed, tile_start, tiles_x, tiles_y, height, width, out_trans, out_last,
            grad_f, grad_t, grad_entries, begin, end), n_tiles, min_chunk=4)
        per_gaussian = torch.zeros(ctx.n_gaussians, 6 + n_channels, dtype=grad_features_img.dtype)
        per_gaussian.index_add_(0, torch.from_numpy(entries), torch.from_numpy(grad_entries).to(per_gaussian.dtype))
        per_gaussian = per_gaussian.to(ctx.device)
        return (per_gaussian[:, 0:2], per_gaussian[:, 2:5], per_gaussian[:, 5], per_gaussian[:, 6:], None, None,
                None)


def render_gaussians_previous(means, quats, scales, opacities, colors, cameras: Cameras,
                              background=(0.0, 0.0, 0.0)) -> dict[str, torch.Tensor]:
    """``render_gaussians`` (CPU path) as of commit 9d0b624."""
    bg = _background(background, means.dtype, means.device)
    projected, features = _prepare(means, quats, scales, opacities, colors, cameras)
    n_views, n = len(cameras), means.shape[0]
    with torch.no_grad():
        depth_key = torch.where(projected.radii > 0, projected.depths, torch.full_like(projected.depths, np.inf))
        order = torch.argsort(depth_key, dim=1, stable=True)
    features_img, transmittance = _TileComposite.apply(
        projected.means2d.reshape(-1, 2), projected.conics.reshape(-1, 3),
        opacities[None].expand(n_views, -1).reshape(-1), features.reshape(n_views * n, features.shape[-1]),
        projected.radii.reshape(-1), order, (n_views, n, cameras.height, cameras.width),
    )
    return _outputs(features_img, transmittance, bg)
