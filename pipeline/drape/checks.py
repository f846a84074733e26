"""Per-frame checks of a draped garment: how many garment edges cross a body or garment triangle.

Counting is exact segment-triangle intersection over candidate pairs found with a k-d tree; pairs sharing a vertex
are not intersections (they are neighbours in the mesh).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree


def mesh_edges(faces: np.ndarray) -> np.ndarray:
    """[E, 2] unique undirected edges of a triangle mesh."""
    faces = np.asarray(faces)
    edges = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    return np.unique(edges, axis=0)


def _segments_cross_triangles(p: np.ndarray, q: np.ndarray, tri: np.ndarray, eps: float = 1e-12) -> np.ndarray:
    """[K] whether segment p-q crosses triangle tri ([K, 3, 3]) at a point strictly inside both (Möller-Trumbore)."""
    direction = q - p
    e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    pvec = np.cross(direction, e2)
    det = (e1 * pvec).sum(1)
    ok = np.abs(det) > eps
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    tvec = p - tri[:, 0]
    u = (tvec * pvec).sum(1) * inv
    qvec = np.cross(tvec, e1)
    v = (direction * qvec).sum(1) * inv
    s = (e2 * qvec).sum(1) * inv
    return ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (s >= 0) & (s <= 1)


def count_edge_triangle_crossings(
    edge_vertices: np.ndarray, edges: np.ndarray, tri_vertices: np.ndarray, faces: np.ndarray, same_mesh: bool
) -> int:
    """Number of (edge, triangle) pairs that intersect; ``same_mesh`` skips pairs that share a vertex."""
    if not len(edges) or not len(faces):
        return 0
    tri = tri_vertices[faces]
    centroid = tri.mean(1)
    tri_radius = np.linalg.norm(tri - centroid[:, None], axis=2).max()
    p, q = edge_vertices[edges[:, 0]], edge_vertices[edges[:, 1]]
    mid = 0.5 * (p + q)
    half_len = 0.5 * np.linalg.norm(q - p, axis=1).max()
    pairs = cKDTree(mid).query_ball_tree(cKDTree(centroid), r=float(tri_radius + half_len) * 1.0001)
    edge_id = np.repeat(np.arange(len(edges)), [len(c) for c in pairs])
    if not len(edge_id):
        return 0
    face_id = np.concatenate([np.asarray(c, dtype=np.int64) for c in pairs])
    if same_mesh:
        shared = (faces[face_id] == edges[edge_id, 0:1]).any(1) | (faces[face_id] == edges[edge_id, 1:2]).any(1)
        edge_id, face_id = edge_id[~shared], face_id[~shared]
    return int(_segments_cross_triangles(p[edge_id], q[edge_id], tri[face_id]).sum())


def garment_body_crossings(garment_m, garment_faces, body_m, body_faces) -> int:
    """Garment edges through body triangles plus body edges through garment triangles."""
    return count_edge_triangle_crossings(garment_m, mesh_edges(garment_faces), body_m, body_faces, False) + (
        count_edge_triangle_crossings(body_m, mesh_edges(body_faces), garment_m, garment_faces, False)
    )


def garment_self_crossings(garment_m, garment_faces) -> int:
    """Garment edges through non-adjacent garment triangles."""
    return count_edge_triangle_crossings(garment_m, mesh_edges(garment_faces), garment_m, garment_faces, True)
