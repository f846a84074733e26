"""Vertex normals and tangent frames of numpy meshes, shared by the exporters, the embedded guide, the splats
stage and the drape GLBs."""

from __future__ import annotations

import numpy as np

from pipeline.geometry.weld import weld_index


def vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted unit vertex normals ``[V, 3]`` (float64); an unused vertex gets +Y, never a zero vector.

    Copies of a vertex split along a UV seam get the same normal (summed over the welded vertex), so no shading
    line shows at the seams.
    """
    v = np.asarray(vertices, dtype=np.float64)
    tri = v[faces]
    face_normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])  # length = 2 x area: area weighting
    first, inverse = weld_index(v)
    corners = inverse[np.asarray(faces, dtype=np.int64).reshape(-1)]
    per_corner = np.repeat(face_normals, 3, axis=0)
    # bincount sums per vertex in one pass (np.add.at is several times slower on 50k faces).
    summed = np.stack([np.bincount(corners, weights=per_corner[:, k], minlength=len(first)) for k in range(3)], axis=1)
    length = np.linalg.norm(summed, axis=1, keepdims=True)
    unit = np.where(length > 1e-20, summed / np.maximum(length, 1e-20), np.array([0.0, 1.0, 0.0]))
    return unit[inverse]


def outward_faces(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """A closed mesh's faces wound counter-clockwise seen from outside (positive signed volume); newton's cloth
    contact culls back faces."""
    tri = np.asarray(vertices, dtype=np.float64)[faces]
    signed_volume = np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])).sum()
    return faces if signed_volume > 0 else faces[:, ::-1].copy()


def tangent_frame(normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit tangents ``[N, 3]`` perpendicular to each unit normal ``[N, 3]`` and to each other.

    The first is ``helper x n`` with helper +Y, or +X where the normal is within ~25 deg of Y (never near parallel).
    """
    helper = np.where(np.abs(normals[:, 1:2]) < 0.9, np.array([[0.0, 1.0, 0.0]]), np.array([[1.0, 0.0, 0.0]]))
    t1 = np.cross(helper, normals)
    t1 /= np.maximum(np.linalg.norm(t1, axis=1, keepdims=True), 1e-12)
    return t1, np.cross(normals, t1)


def corner_normals(vertices: np.ndarray, faces: np.ndarray, crease_deg: float) -> np.ndarray:
    """Unit normals ``[F, 3, 3]`` at each face's corners, smooth except across creases.

    A corner's normal is the area-weighted mean of the normals of the faces round its vertex that turn less than
    ``crease_deg`` from its own face (a renderer's auto-smooth): a sleeve's facets share one normal at a vertex,
    while the two sides of a pressed pleat, a button's rim or a hem's turn keep their own. Copies of a vertex split
    along a UV seam count as one vertex.
    """
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.int64)
    tri = v[f]
    weighted = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    unit = weighted / np.maximum(np.linalg.norm(weighted, axis=1, keepdims=True), 1e-20)
    _, inverse = weld_index(v)
    corner_vertex = inverse[f.reshape(-1)]
    a, b = _corner_pairs_at_vertices(corner_vertex)
    same_side = (unit[a // 3] * unit[b // 3]).sum(1) >= np.cos(np.radians(crease_deg))
    a, b = a[same_side], b[same_side]
    summed = np.stack([np.bincount(a, weights=weighted[b // 3, k], minlength=len(corner_vertex)) for k in range(3)],
                      axis=1)
    length = np.linalg.norm(summed, axis=1, keepdims=True)
    per_corner = np.where(length > 1e-20, summed / np.maximum(length, 1e-20), np.repeat(unit, 3, axis=0))
    return per_corner.reshape(-1, 3, 3)


def _corner_pairs_at_vertices(corner_vertex: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every ordered pair (a, b) of corners (flat indices, ``face * 3 + k``) at the same vertex, each corner with
    itself included."""
    order = np.argsort(corner_vertex, kind="stable")
    counts = np.bincount(corner_vertex)
    starts = np.cumsum(counts) - counts
    degree = counts[corner_vertex[order]]
    rows = np.repeat(np.arange(len(order)), degree)
    within = np.arange(len(rows)) - np.repeat(np.cumsum(degree) - degree, degree)
    partner = starts[corner_vertex[order][rows]] + within
    return order[rows], order[partner]
