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
