"""Band-limited value noise on 3D points (hash lattice, smooth interpolation), seedable and vectorised."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def _lattice_value(ix: int, iy: int, iz: int, salt: int) -> float:
    """A pseudo-random value in [-1, 1] per integer cell (stable across runs and machines)."""
    h = (ix * 73856093) ^ (iy * 19349663) ^ (iz * 83492791) ^ salt
    h &= 0x7FFFFFFF
    h = ((h ^ (h >> 13)) * 1274126177) & 0x7FFFFFFF
    h ^= h >> 16
    return (h & 0xFFFF) / 32767.5 - 1.0


# Serial on purpose: numba's parallel regions fight torch's OpenMP threads for the cores (see pipeline.render._threads).
@njit(cache=True, nogil=True)
def _value_noise(points: np.ndarray, cell_m: float, salt: int) -> np.ndarray:
    out = np.empty(points.shape[0])
    for i in range(points.shape[0]):
        x, y, z = points[i, 0] / cell_m, points[i, 1] / cell_m, points[i, 2] / cell_m
        bx, by, bz = np.floor(x), np.floor(y), np.floor(z)
        fx, fy, fz = x - bx, y - by, z - bz
        wx, wy, wz = fx * fx * (3 - 2 * fx), fy * fy * (3 - 2 * fy), fz * fz * (3 - 2 * fz)
        ix, iy, iz = int(bx), int(by), int(bz)
        acc = 0.0
        for cx in range(2):
            ax = wx if cx else 1.0 - wx
            for cy in range(2):
                ay = wy if cy else 1.0 - wy
                for cz in range(2):
                    az = wz if cz else 1.0 - wz
                    acc += ax * ay * az * _lattice_value(ix + cx, iy + cy, iz + cz, salt)
        out[i] = acc
    return out


def value_noise(points: np.ndarray, cell_m: float, seed: int) -> np.ndarray:
    """``[N]`` smooth noise in about [-1, 1] with features about ``cell_m`` apart, at ``points [N, 3]`` metres."""
    salt = int(seed * 2654435761 % (2**31))
    return _value_noise(np.ascontiguousarray(points, dtype=np.float64), float(cell_m), salt)


def fbm(points: np.ndarray, cell_m: float, seed: int, octaves: int, footprint_m: np.ndarray | float) -> np.ndarray:
    """Fractal sum of value-noise octaves; octaves finer than about two pixel footprints fade out (no aliasing)."""
    total = np.zeros(len(points))
    norm = 0.0
    amp = 1.0
    for k in range(octaves):
        cell = cell_m / (2.0**k)
        total += amp * band_limit(cell, footprint_m) * value_noise(points, cell, seed + 101 * k)
        norm += amp
        amp *= 0.5
    return total / norm


def band_limit(feature_m: float | np.ndarray, footprint_m: np.ndarray | float) -> np.ndarray:
    """1 for features much larger than the pixel footprint, fading to 0 below about two footprints."""
    ratio = np.asarray(feature_m) / np.maximum(np.asarray(footprint_m, dtype=np.float64), 1e-9)
    return np.clip((ratio - 2.0) / 2.0, 0.0, 1.0)
