"""Signed distance to the body (positive outside): exact queries and a cached, interpolated grid for fields.

Exact queries use libigl's AABB tree and fast winding number through gpytoolbox; the body mesh is closed, so
the winding number gives a clean inside/outside. Garment fields need the distance at hundreds of thousands of
points per template, so a grid of it is computed once per body, cached on disk beside the body, and sampled
with cubic B-splines (smooth, so the garment level set comes out smooth too).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

GRID_SPACING_M = 0.012
"""Grid step of the cached body distance field (~0.6 M samples over the body; the garment ease is >= 6 mm
and clearance is enforced afterwards with exact queries, so the interpolation error only shapes the fit)."""
GRID_MARGIN_M = 0.2
"""How far the grid reaches beyond the body's bounding box (larger than any ease or flare near the body)."""


class BodyDistanceQuery:
    """Exact signed distance to one mesh; builds its acceleration structures once."""

    def __init__(self, vertices: np.ndarray, faces: np.ndarray) -> None:
        import gpytoolbox

        self.vertices = np.ascontiguousarray(vertices, dtype=np.float64)
        self.faces = np.ascontiguousarray(faces, dtype=np.int64)
        self._tree = gpytoolbox.squared_distance_precompute(self.vertices, self.faces)
        self._bvh = gpytoolbox.fast_winding_number_precompute(self.vertices, self.faces)

    def signed_distance(self, points: np.ndarray) -> np.ndarray:
        """Signed distance [N] (m, positive outside) of ``points`` [N, 3]."""
        import gpytoolbox

        points = np.ascontiguousarray(np.asarray(points, dtype=np.float64).reshape(-1, 3))
        if len(points) == 0:
            return np.zeros(0)
        distance, _, _ = gpytoolbox.signed_distance(
            points, self.vertices, self.faces, cpp_aabb=self._tree, fwn_bvh=self._bvh
        )
        return np.asarray(distance, dtype=np.float64)

    def closest_points(self, points: np.ndarray) -> np.ndarray:
        """Closest body-surface points [N, 3] to ``points`` [N, 3]."""
        import gpytoolbox

        points = np.ascontiguousarray(np.asarray(points, dtype=np.float64).reshape(-1, 3))
        _, face_index, bary = gpytoolbox.squared_distance(
            points, self.vertices, self.faces, use_cpp=True, cpp_aabb=self._tree
        )
        tri = self.vertices[self.faces[face_index]]
        return np.einsum("nk,nkd->nd", bary, tri)


@dataclass(frozen=True)
class DistanceGrid:
    """Signed distance sampled on a regular grid: ``values[i, j, k]`` at ``origin + spacing * (i, j, k)``."""

    origin_m: np.ndarray
    spacing_m: float
    values: np.ndarray
    """[NX, NY, NZ] float32 signed distances (m)."""

    def spline_coefficients(self) -> np.ndarray:
        return ndimage.spline_filter(self.values.astype(np.float64), order=3, mode="nearest")

    def sample(self, points: np.ndarray, coefficients: np.ndarray | None = None) -> np.ndarray:
        """Cubic-interpolated signed distance [N] at ``points`` [N, 3]; beyond the grid it grows with the gap."""
        points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        coeffs = self.spline_coefficients() if coefficients is None else coefficients
        index = (points - self.origin_m) / self.spacing_m
        upper = np.array(self.values.shape, dtype=np.float64) - 1
        clamped = np.clip(index, 0, upper)
        inside = ndimage.map_coordinates(coeffs, clamped.T, order=3, mode="nearest", prefilter=False)
        overshoot_m = np.linalg.norm((index - clamped) * self.spacing_m, axis=1)
        return inside + overshoot_m


def build_distance_grid(query: BodyDistanceQuery, spacing_m: float = GRID_SPACING_M) -> DistanceGrid:
    """Sample the exact signed distance of the body on a grid covering it plus ``GRID_MARGIN_M``."""
    lo = query.vertices.min(axis=0) - GRID_MARGIN_M
    hi = query.vertices.max(axis=0) + GRID_MARGIN_M
    counts = np.ceil((hi - lo) / spacing_m).astype(int) + 1
    axes = [lo[d] + spacing_m * np.arange(counts[d]) for d in range(3)]
    grid_points = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    values = query.signed_distance(grid_points).reshape(*counts).astype(np.float32)
    return DistanceGrid(origin_m=lo, spacing_m=float(spacing_m), values=values)
