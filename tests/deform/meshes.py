"""Small open meshes for the deformer's tests: a tube is the simplest garment (a skirt: waist and hem)."""

from __future__ import annotations

import numpy as np


def tube(
    n_around: int = 24, n_rows: int = 10, radius: float = 0.3, height: float = 0.6
) -> tuple[np.ndarray, np.ndarray]:
    """An open cylinder along Y, outward-facing, with two boundary loops (top y = height/2, bottom -height/2)."""
    theta = np.linspace(0.0, 2.0 * np.pi, n_around, endpoint=False)
    ys = np.linspace(-height / 2, height / 2, n_rows)
    verts = np.array([[radius * np.sin(t), y, radius * np.cos(t)] for y in ys for t in theta])
    faces = []
    for j in range(n_rows - 1):
        for i in range(n_around):
            a, b = j * n_around + i, j * n_around + (i + 1) % n_around
            c, d = a + n_around, b + n_around
            faces += [[a, b, c], [b, d, c]]
    return verts, np.asarray(faces, dtype=np.int64)


def grid(n: int = 6, size: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """A flat square sheet in the XY plane facing +Z, one boundary loop."""
    xs = np.linspace(0.0, size, n)
    verts = np.array([[x, y, 0.0] for y in xs for x in xs])
    faces = []
    for j in range(n - 1):
        for i in range(n - 1):
            a, b, c, d = j * n + i, j * n + i + 1, (j + 1) * n + i, (j + 1) * n + i + 1
            faces += [[a, b, d], [a, d, c]]
    return verts, np.asarray(faces, dtype=np.int64)


