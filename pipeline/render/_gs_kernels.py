"""Gaussian splatting, numba half: tile binning, front-to-back compositing and its hand-written backward.

Gaussians are flattened over views (index ``g = view * N + n``) and tiles over views (``view * T + tile``),
so one call renders the whole batch. Per pixel, with the Gaussians of its tile sorted near to far:
``alpha_i = min(0.99, o_i exp(power_i))``, skipped when ``alpha_i < 1/255`` or beyond 3 sigma; colour
``C = sum_i f_i alpha_i T_i`` with ``T_i = prod_{j<i} (1 - alpha_j)``; the loop stops before the Gaussian that
would bring ``T`` under 1e-4 (3DGS's early termination). The backward walks the same list far to near.
"""

from __future__ import annotations

import numpy as np
from numba import njit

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
def pixel_extents(conics, opacities, radii):
    """``[G, 2]`` half-widths (px) of the box around each mean outside which the Gaussian adds nothing.

    A pixel counts only where ``power >= POWER_MIN`` and ``opacity * exp(power) >= ALPHA_MIN``, i.e. inside the
    ellipse ``-power <= tau`` with ``tau = min(-POWER_MIN, ln(255 opacity))``; its bounding box has half-widths
    ``sqrt(2 tau Sigma_xx)``, ``sqrt(2 tau Sigma_yy)`` (``Sigma`` the inverse of the conic). Much tighter than the
    3-sigma square of ``radii`` for faint or thin Gaussians. ``-1`` where nothing is drawn. The compositing loops
    still test every pixel exactly; the box only says where to look, so it carries a small safety margin.
    """
    n = len(radii)
    out = np.empty((n, 2), dtype=conics.dtype)
    for g in range(n):
        out[g, 0] = -1.0
        out[g, 1] = -1.0
        o = opacities[g]
        if radii[g] <= 0 or not o * 255.0 > 0.999:  # below ALPHA_MIN even at the mean (with rounding room)
            continue
        a, b, c = conics[g, 0], conics[g, 1], conics[g, 2]
        det = a * c - b * b
        if not det > 0.0:
            continue
        tau = max(min(-POWER_MIN, np.log(o * 255.0)), 0.0) * (1.0 + 1e-4) + 1e-4
        out[g, 0] = np.sqrt(2.0 * tau * c / det) + 1e-3
        out[g, 1] = np.sqrt(2.0 * tau * a / det) + 1e-3
    return out


@njit(cache=True, nogil=True)
def bin_gaussians(means2d, extents, order, n_views, n_per_view, tiles_x, tiles_y):
    """Tile lists, each sorted near to far.

    Args:
        means2d: ``[B*N, 2]`` pixel means; extents: ``[B*N, 2]`` from ``pixel_extents`` (negative = skip).
        order: ``[B, N]`` int64 per-view indices (into ``0..N``) sorted by depth.
    Returns:
        tile_start ``[B*T + 1]`` int64 and entries ``[M]`` int64 flattened Gaussian indices.
    """
    n_tiles = tiles_x * tiles_y
    counts = np.zeros(n_views * n_tiles + 1, dtype=np.int64)
    for g in range(n_views * n_per_view):
        if extents[g, 0] < 0.0:
            continue
        x0, x1 = _tile_range(means2d[g, 0], extents[g, 0], tiles_x)
        y0, y1 = _tile_range(means2d[g, 1], extents[g, 1], tiles_y)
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
            if extents[g, 0] < 0.0:
                continue
            x0, x1 = _tile_range(means2d[g, 0], extents[g, 0], tiles_x)
            y0, y1 = _tile_range(means2d[g, 1], extents[g, 1], tiles_y)
            for ty in range(y0, y1 + 1):
                for tx in range(x0, x1 + 1):
                    t = base + ty * tiles_x + tx
                    entries[fill[t]] = g
                    fill[t] += 1
    return tile_start, entries


@njit(cache=True, nogil=True)
def pack_entries(means2d, conics, opacities, features, extents, entries):
    """Per tile-list entry, the Gaussian's ``(x, y, a, b, c, opacity, extent x, extent y)`` ``[M, 8]`` and
    features ``[M, C]``.

    Copied into tile order so the compositing loops stream through memory instead of gathering.
    """
    n = len(entries)
    geometry = np.empty((n, 8), dtype=features.dtype)
    packed_features = np.empty((n, features.shape[1]), dtype=features.dtype)
    for i in range(n):
        g = entries[i]
        geometry[i, 0] = means2d[g, 0]
        geometry[i, 1] = means2d[g, 1]
        geometry[i, 2] = conics[g, 0]
        geometry[i, 3] = conics[g, 1]
        geometry[i, 4] = conics[g, 2]
        geometry[i, 5] = opacities[g]
        geometry[i, 6] = extents[g, 0]
        geometry[i, 7] = extents[g, 1]
        for ch in range(features.shape[1]):
            packed_features[i, ch] = features[g, ch]
    return geometry, packed_features


@njit(cache=True, nogil=True, inline="always")
def _span(mean, extent, lo, hi):
    """Pixels ``[first, last]`` of ``[lo, hi)`` whose centres lie within ``extent`` of ``mean``."""
    first = max(lo, int(np.ceil(mean - extent - 0.5)))
    last = min(hi - 1, int(np.floor(mean + extent - 0.5)))
    return first, last


def kernel_constants(dtype, height: int, width: int) -> np.ndarray:
    """The compositing kernels' constants in ``dtype``, then the pixel-centre coordinates ``0.5, 1.5, ...``."""
    head = [0.5, 1.0, POWER_MIN, ALPHA_MIN, ALPHA_MAX, T_MIN]
    return np.concatenate([np.array(head), np.arange(max(height, width)) + 0.5]).astype(dtype)


@njit(cache=True, nogil=True, inline="always")
def _unpack(constants):
    return constants[0], constants[1], constants[2], constants[3], constants[4], constants[5]


@njit(cache=True, nogil=True, fastmath=True)
def composite_forward(geometry, features, tile_start, tiles_x, tiles_y, height, width, constants,
                      out_features, out_transmittance, out_last, tile_begin, tile_end):
    """Composite tiles ``[tile_begin, tile_end)`` (global ids) into the ``[B, H, W, ...]`` outputs.

    ``geometry [M, 8]`` and ``features [M, C]`` are per tile-list entry (``pack_entries``). Gaussian-major: each
    entry, near to far, updates only the tile's pixels inside its box, which keep their own transmittance and
    stop (for good) at the entry that would take it under ``T_MIN``; per pixel this is the same sequence of
    operations as walking the list pixel by pixel, without testing every entry at every pixel.

    ``out_last[b, y, x]`` gets one past the tile-list position of the last Gaussian composited (for backward).
    ``constants`` is ``kernel_constants(dtype, ...)``: with float32 inputs the per-pixel arithmetic stays in
    float32 (a Python float literal would widen it to float64, measured ~20% slower).
    """
    n_channels = features.shape[1]
    n_tiles = tiles_x * tiles_y
    tile_pixels = TILE_PX * TILE_PX
    half, one, power_min, alpha_min, alpha_max, t_min = _unpack(constants)
    centres = constants[6:]
    trans = np.empty(tile_pixels, dtype=features.dtype)
    acc = np.empty((tile_pixels, n_channels), dtype=features.dtype)
    last = np.empty(tile_pixels, dtype=np.int64)
    done = np.empty(tile_pixels, dtype=np.bool_)
    for t in range(tile_begin, tile_end):
        b = t // n_tiles
        local = t - b * n_tiles
        ty, tx = local // tiles_x, local % tiles_x
        row0, col0 = ty * TILE_PX, tx * TILE_PX
        row1, col1 = min(row0 + TILE_PX, height), min(col0 + TILE_PX, width)
        span_w = col1 - col0
        n_pix = (row1 - row0) * span_w
        start, stop = tile_start[t], tile_start[t + 1]
        for p in range(n_pix):
            trans[p] = 1.0
            last[p] = start
            done[p] = False
            for ch in range(n_channels):
                acc[p, ch] = 0.0
        n_done = 0
        for i in range(start, stop):
            if n_done == n_pix:
                break
            mx, my = geometry[i, 0], geometry[i, 1]
            c_lo, c_hi = _span(mx, geometry[i, 6], col0, col1)
            r_lo, r_hi = _span(my, geometry[i, 7], row0, row1)
            a, bb, c, opacity = geometry[i, 2], geometry[i, 3], geometry[i, 4], geometry[i, 5]
            for row in range(r_lo, r_hi + 1):
                dy = centres[row] - my
                base = (row - row0) * span_w - col0
                for col in range(c_lo, c_hi + 1):
                    p = base + col
                    if done[p]:
                        continue
                    dx = centres[col] - mx
                    power = -half * (a * dx * dx + c * dy * dy) - bb * dx * dy
                    if power > 0 or power < power_min:
                        continue
                    alpha = min(alpha_max, opacity * np.exp(power))
                    if alpha < alpha_min:
                        continue
                    next_trans = trans[p] * (one - alpha)
                    if next_trans < t_min:
                        done[p] = True
                        n_done += 1
                        continue
                    weight = alpha * trans[p]
                    for ch in range(n_channels):
                        acc[p, ch] += weight * features[i, ch]
                    trans[p] = next_trans
                    last[p] = i + 1
        for row in range(row0, row1):
            for col in range(col0, col1):
                p = (row - row0) * span_w + col - col0
                for ch in range(n_channels):
                    out_features[b, row, col, ch] = acc[p, ch]
                out_transmittance[b, row, col] = trans[p]
                out_last[b, row, col] = last[p]


@njit(cache=True, nogil=True, fastmath=True)
def composite_backward(geometry, features, tile_start, tiles_x, tiles_y, height, width, constants,
                       out_transmittance, out_last, grad_features_img, grad_transmittance_img,
                       grad_entries, tile_begin, tile_end):
    """Gradients per tile-list entry, ``grad_entries [M, 6 + C]``: d mean2d (2), d conic (3), d opacity, d f.

    Gaussian-major like the forward, far to near: each pixel unwinds its own transmittance and the colour
    composited behind the current entry. Entries belong to one tile, and a tile to one thread, so there are no
    write races; the caller sums the rows of each Gaussian.
    """
    n_channels = features.shape[1]
    n_tiles = tiles_x * tiles_y
    tile_pixels = TILE_PX * TILE_PX
    dtype = features.dtype
    half, one, power_min, alpha_min, alpha_max, _ = _unpack(constants)
    centres = constants[6:]
    trans = np.empty(tile_pixels, dtype=dtype)  # transmittance after the entry being visited
    final_trans = np.empty(tile_pixels, dtype=dtype)
    grad_final = np.empty(tile_pixels, dtype=dtype)
    rec = np.empty((tile_pixels, n_channels), dtype=dtype)  # colour composited behind the entry
    grad_img = np.empty((tile_pixels, n_channels), dtype=dtype)
    last = np.empty(tile_pixels, dtype=np.int64)
    grad_f = np.empty(n_channels, dtype=dtype)
    for t in range(tile_begin, tile_end):
        b = t // n_tiles
        local = t - b * n_tiles
        ty, tx = local // tiles_x, local % tiles_x
        row0, col0 = ty * TILE_PX, tx * TILE_PX
        row1, col1 = min(row0 + TILE_PX, height), min(col0 + TILE_PX, width)
        span_w = col1 - col0
        start = tile_start[t]
        max_last = start
        for row in range(row0, row1):
            for col in range(col0, col1):
                p = (row - row0) * span_w + col - col0
                final_trans[p] = out_transmittance[b, row, col]
                trans[p] = final_trans[p]
                grad_final[p] = grad_transmittance_img[b, row, col]
                last[p] = out_last[b, row, col]
                max_last = max(max_last, last[p])
                for ch in range(n_channels):
                    rec[p, ch] = 0.0
                    grad_img[p, ch] = grad_features_img[b, row, col, ch]
        for i in range(max_last - 1, start - 1, -1):
            mx, my = geometry[i, 0], geometry[i, 1]
            c_lo, c_hi = _span(mx, geometry[i, 6], col0, col1)
            r_lo, r_hi = _span(my, geometry[i, 7], row0, row1)
            a, bb, c, opacity = geometry[i, 2], geometry[i, 3], geometry[i, 4], geometry[i, 5]
            g_mx = g_my = g_a = g_b = g_c = g_o = 0.0
            for ch in range(n_channels):
                grad_f[ch] = 0.0
            touched = False
            for row in range(r_lo, r_hi + 1):
                dy = centres[row] - my
                base = (row - row0) * span_w - col0
                for col in range(c_lo, c_hi + 1):
                    p = base + col
                    if i >= last[p]:
                        continue
                    dx = centres[col] - mx
                    power = -half * (a * dx * dx + c * dy * dy) - bb * dx * dy
                    if power > 0 or power < power_min:
                        continue
                    gauss = np.exp(power)
                    raw_alpha = opacity * gauss
                    alpha = min(alpha_max, raw_alpha)
                    if alpha < alpha_min:
                        continue
                    touched = True
                    one_minus = one - alpha
                    trans_before = trans[p] / one_minus
                    weight = alpha * trans_before
                    grad_alpha = 0.0
                    for ch in range(n_channels):
                        grad_c = grad_img[p, ch]
                        grad_f[ch] += weight * grad_c
                        grad_alpha += (features[i, ch] - rec[p, ch]) * trans_before * grad_c
                        rec[p, ch] = alpha * features[i, ch] + one_minus * rec[p, ch]
                    grad_alpha -= grad_final[p] * final_trans[p] / one_minus
                    trans[p] = trans_before
                    if raw_alpha >= alpha_max:
                        continue  # clamped: alpha does not move with this Gaussian's parameters
                    g_o += gauss * grad_alpha
                    grad_power = alpha * grad_alpha
                    g_mx += grad_power * (a * dx + bb * dy)
                    g_my += grad_power * (c * dy + bb * dx)
                    g_a += grad_power * (-half * dx * dx)
                    g_b += grad_power * (-dx * dy)
                    g_c += grad_power * (-half * dy * dy)
            if touched:
                grad_entries[i, 0] = g_mx
                grad_entries[i, 1] = g_my
                grad_entries[i, 2] = g_a
                grad_entries[i, 3] = g_b
                grad_entries[i, 4] = g_c
                grad_entries[i, 5] = g_o
                for ch in range(n_channels):
                    grad_entries[i, 6 + ch] = grad_f[ch]


@njit(cache=True, nogil=True)
def sum_entries(grad_entries, entries, n_gaussians):
    """``[G, 6 + C]``: the rows of ``grad_entries`` summed per Gaussian."""
    out = np.zeros((n_gaussians, grad_entries.shape[1]), dtype=grad_entries.dtype)
    for i in range(len(entries)):
        g = entries[i]
        for ch in range(grad_entries.shape[1]):
            out[g, ch] += grad_entries[i, ch]
    return out
