"""Numba kernels of the multi-resolution hash encoding (Müller et al. 2022): forward and hand-written backward.

Serial ``nogil`` kernels over a ``[start, stop)`` range, so ``pipeline.render._threads.run_chunks`` can split the
forward over points and the backward over levels (each level owns its table slice, so threads never write the
same entry).
"""

from __future__ import annotations

import numpy as np
from numba import njit

# Spatial-hash primes of instant-ngp (the first is 1 so a 1D grid is not scrambled).
PRIME_Y = 2654435761
PRIME_Z = 805459861


@njit(cache=True, nogil=True, inline="always")
def _corner_index(x: int, y: int, z: int, res: int, dense: bool, table_mask: int) -> int:
    if dense:
        side = res + 1
        return x + side * (y + side * z)
    return (x ^ (y * PRIME_Y) ^ (z * PRIME_Z)) & table_mask


@njit(cache=True, nogil=True)
def encode_forward(
    points: np.ndarray, table: np.ndarray, resolutions: np.ndarray, dense: np.ndarray,
    out: np.ndarray, start: int, stop: int,
) -> None:
    """Trilinear lookup of points ``[N, 3]`` (in [0, 1]) in ``table [L, T, F]``; writes ``out [N, L * F]``."""
    n_levels, table_size, n_feat = table.shape
    mask = table_size - 1
    # Level-major, as in the backward: one level's table slice stays in cache while the points stream past.
    for level in range(n_levels):
        res = resolutions[level]
        for n in range(start, stop):
            px, py, pz = points[n, 0] * res, points[n, 1] * res, points[n, 2] * res
            x0, y0, z0 = min(max(int(np.floor(px)), 0), res - 1), min(max(int(np.floor(py)), 0), res - 1), \
                min(max(int(np.floor(pz)), 0), res - 1)
            fx, fy, fz = px - x0, py - y0, pz - z0
            for f in range(n_feat):
                out[n, level * n_feat + f] = 0.0
            for corner in range(8):
                cx, cy, cz = corner & 1, (corner >> 1) & 1, (corner >> 2) & 1
                w = (fx if cx else 1.0 - fx) * (fy if cy else 1.0 - fy) * (fz if cz else 1.0 - fz)
                idx = _corner_index(x0 + cx, y0 + cy, z0 + cz, res, dense[level], mask)
                for f in range(n_feat):
                    out[n, level * n_feat + f] += w * table[level, idx, f]


@njit(cache=True, nogil=True)
def encode_backward(
    points: np.ndarray, grad_out: np.ndarray, resolutions: np.ndarray, dense: np.ndarray,
    grad_table: np.ndarray, level_start: int, level_stop: int,
) -> None:
    """Accumulate ``d loss / d table`` into ``grad_table [L, T, F]`` for levels ``[level_start, level_stop)``."""
    n_points = points.shape[0]
    table_size, n_feat = grad_table.shape[1], grad_table.shape[2]
    mask = table_size - 1
    for level in range(level_start, level_stop):
        res = resolutions[level]
        for n in range(n_points):
            px, py, pz = points[n, 0] * res, points[n, 1] * res, points[n, 2] * res
            x0, y0, z0 = min(max(int(np.floor(px)), 0), res - 1), min(max(int(np.floor(py)), 0), res - 1), \
                min(max(int(np.floor(pz)), 0), res - 1)
            fx, fy, fz = px - x0, py - y0, pz - z0
            for corner in range(8):
                cx, cy, cz = corner & 1, (corner >> 1) & 1, (corner >> 2) & 1
                w = (fx if cx else 1.0 - fx) * (fy if cy else 1.0 - fy) * (fz if cz else 1.0 - fz)
                idx = _corner_index(x0 + cx, y0 + cy, z0 + cz, res, dense[level], mask)
                for f in range(n_feat):
                    grad_table[level, idx, f] += w * grad_out[n, level * n_feat + f]
