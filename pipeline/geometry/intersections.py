"""Self-intersections: triangle pairs that share no vertex and cross each other.

Broad phase: candidate pairs whose bounding spheres overlap (a KD-tree over face centroids). Narrow phase: two
triangles in general position intersect exactly when an edge of one crosses the other, tested with a
segment-triangle (Moller-Trumbore) test in numba. Coplanar overlaps are not counted; on a smooth garment
they would need two exactly coplanar, non-adjacent faces.
"""

from __future__ import annotations

import numba
import numpy as np
from scipy.spatial import cKDTree


@numba.njit(cache=True)
def _segment_hits_triangle(p, q, a, b, c) -> bool:
    eps = 1e-12
    d = q - p
    e1 = b - a
    e2 = c - a
    h = np.cross(d, e2)
    det = np.dot(e1, h)
    if abs(det) < eps:
        return False
    inv = 1.0 / det
    s = p - a
    u = inv * np.dot(s, h)
    if u < 0.0 or u > 1.0:
        return False
    qv = np.cross(s, e1)
    v = inv * np.dot(d, qv)
    if v < 0.0 or u + v > 1.0:
        return False
    t = inv * np.dot(e2, qv)
    return 0.0 <= t <= 1.0


@numba.njit(cache=True)
def _triangles_cross(t1, t2) -> bool:
    for k in range(3):
        if _segment_hits_triangle(t1[k], t1[(k + 1) % 3], t2[0], t2[1], t2[2]):
            return True
        if _segment_hits_triangle(t2[k], t2[(k + 1) % 3], t1[0], t1[1], t1[2]):
            return True
    return False


@numba.njit(cache=True)
def _flag_crossing_pairs(vertices, faces, pairs) -> np.ndarray:
    hit = np.zeros(len(pairs), dtype=np.bool_)
    for i in range(len(pairs)):
        f, g = pairs[i, 0], pairs[i, 1]
        shared = False
        for a in range(3):
            for b in range(3):
                if faces[f, a] == faces[g, b]:
                    shared = True
        if shared:
            continue
        hit[i] = _triangles_cross(vertices[faces[f]], vertices[faces[g]])
    return hit


def self_intersecting_pairs(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Face index pairs [K, 2] (f < g) that share no vertex and intersect."""
    vertices = np.ascontiguousarray(vertices, dtype=np.float64)
    faces = np.ascontiguousarray(faces, dtype=np.int64)
    tri = vertices[faces]
    centroid = tri.mean(axis=1)
    radius = np.linalg.norm(tri - centroid[:, None], axis=2).max(axis=1)
    pairs = cKDTree(centroid).query_pairs(r=2.0 * float(radius.max()), output_type="ndarray")
    if len(pairs) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    gap = np.linalg.norm(centroid[pairs[:, 0]] - centroid[pairs[:, 1]], axis=1)
    pairs = pairs[gap <= radius[pairs[:, 0]] + radius[pairs[:, 1]]]
    hit = _flag_crossing_pairs(vertices, faces, np.ascontiguousarray(pairs, dtype=np.int64))
    return np.sort(pairs[hit], axis=1)


def self_intersection_count(vertices: np.ndarray, faces: np.ndarray) -> int:
    """How many non-adjacent face pairs intersect."""
    return int(len(self_intersecting_pairs(vertices, faces)))
