"""Flat rectangular panels for the sewing tests."""

from __future__ import annotations

import numpy as np


def rectangle(width_m: float, height_m: float, nu: int, nv: int) -> tuple[np.ndarray, np.ndarray]:
    """A grid panel: [nu * nv, 2] UV (U across, V up) and CCW triangles; vertex (i, j) is j * nu + i."""
    u, v = np.meshgrid(np.linspace(0.0, width_m, nu), np.linspace(0.0, height_m, nv))
    uv = np.stack([u.ravel(), v.ravel()], 1)
    faces = []
    for j in range(nv - 1):
        for i in range(nu - 1):
            a = j * nu + i
            faces += [[a, a + 1, a + nu], [a + 1, a + nu + 1, a + nu]]
    return uv, np.asarray(faces)


def side_columns(nu: int, nv: int) -> tuple[np.ndarray, np.ndarray]:
    """Vertex indices of the left (U = 0) and right (U = width) edges, bottom to top."""
    rows = np.arange(nv) * nu
    return rows, rows + nu - 1
