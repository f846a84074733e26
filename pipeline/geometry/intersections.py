"""Self-intersections: triangle pairs that share no vertex and cross each other; and the triangle pairs of two
meshes that cross each other (cloth through a body).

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


@numba.njit(cache=True)
def _flag_crossing_between(vertices_a, faces_a, vertices_b, faces_b, pairs) -> np.ndarray:
    hit = np.zeros(len(pairs), dtype=np.bool_)
    for i in range(len(pairs)):
        hit[i] = _triangles_cross(vertices_a[faces_a[pairs[i, 0]]], vertices_b[faces_b[pairs[i, 1]]])
    return hit


def crossing_pairs_between(vertices_a: np.ndarray, faces_a: np.ndarray, vertices_b: np.ndarray,
                           faces_b: np.ndarray) -> np.ndarray:
    """[K, 2] (face of mesh a, face of mesh b) pairs that cross: an edge of either passes through the other, as
    ipctk's intersection test sees them, however shallow (a body bump grazing a cloth triangle)."""
    vertices_a = np.ascontiguousarray(vertices_a, dtype=np.float64)
    vertices_b = np.ascontiguousarray(vertices_b, dtype=np.float64)
    faces_a = np.ascontiguousarray(faces_a, dtype=np.int64)
    faces_b = np.ascontiguousarray(faces_b, dtype=np.int64)
    if len(faces_a) == 0 or len(faces_b) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    tri_a, tri_b = vertices_a[faces_a], vertices_b[faces_b]
    centroid_a, centroid_b = tri_a.mean(axis=1), tri_b.mean(axis=1)
    radius_a = np.linalg.norm(tri_a - centroid_a[:, None], axis=2).max(axis=1)
    radius_b = np.linalg.norm(tri_b - centroid_b[:, None], axis=2).max(axis=1)
    near = cKDTree(centroid_b).query_ball_point(centroid_a, r=radius_a + float(radius_b.max()))
    a = np.repeat(np.arange(len(faces_a)), [len(n) for n in near])
    if len(a) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    b = np.concatenate([np.asarray(n, dtype=np.int64) for n in near])
    gap = np.linalg.norm(centroid_a[a] - centroid_b[b], axis=1)
    pairs = np.stack([a, b], 1)[gap <= radius_a[a] + radius_b[b]]
    hit = _flag_crossing_between(vertices_a, faces_a, vertices_b, faces_b, np.ascontiguousarray(pairs))
    return pairs[hit]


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
