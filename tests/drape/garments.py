"""Open garment meshes built around a body for the drape tests (no template generator needed)."""

from __future__ import annotations

import numpy as np


def tube_faces(n_around: int, n_rings: int) -> np.ndarray:
    """Triangles of a tube with ``n_rings`` rings of ``n_around`` vertices, open at both ends."""
    faces = []
    for r in range(n_rings - 1):
        for k in range(n_around):
            a, b = r * n_around + k, r * n_around + (k + 1) % n_around
            c, d = a + n_around, b + n_around
            faces += [[a, c, b], [b, c, d]]
    return np.asarray(faces, dtype=np.int64)


def skirt_around(body_vertices_m: np.ndarray, top_y_m: float, bottom_y_m: float, n_around: int, n_rings: int,
                 ease_m: float = 0.02) -> tuple[np.ndarray, np.ndarray]:
    """A flared tube from ``top_y_m`` down to ``bottom_y_m`` that clears the body by ``ease_m`` at every ring."""
    heights = np.linspace(top_y_m, bottom_y_m, n_rings)
    angles = np.linspace(0.0, 2 * np.pi, n_around, endpoint=False)
    torso = body_vertices_m[np.abs(body_vertices_m[:, 0]) < 0.25]
    rings, radius_so_far = [], 0.0
    for y in heights:
        band = torso[np.abs(torso[:, 1] - y) < 0.03]
        centre = np.array([0.0, band[:, 2].mean()])
        radial = np.linalg.norm(band[:, [0, 2]] - centre, axis=1).max()
        radius_so_far = max(radius_so_far, radial + ease_m)  # a skirt only widens downwards
        rings.append(np.stack([centre[0] + radius_so_far * np.sin(angles), np.full(n_around, y),
                               centre[1] + radius_so_far * np.cos(angles)], 1))
    return np.concatenate(rings), tube_faces(n_around, n_rings)
