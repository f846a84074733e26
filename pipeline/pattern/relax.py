"""Smoothing out the few thin triangles a settle leaves (cloth sheared at a corner), without changing the mesh's
connectivity: the panel ids and pattern coordinates of every vertex stay valid."""

from __future__ import annotations

import numpy as np


def face_min_angles_deg(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Each face's smallest corner angle (degrees)."""
    from pipeline.geometry.quality import corner_angles_deg

    return corner_angles_deg(vertices, faces).min(axis=1)


def relax_thin_triangles(vertices: np.ndarray, faces: np.ndarray, min_angle_deg: float, rounds: int = 30,
                         step: float = 0.5) -> np.ndarray:
    """Move the corners of triangles under ``min_angle_deg`` (+1 deg of margin) part way to their neighbours'
    average, within the surface's tangent plane (boundary vertices along their boundary neighbours only)."""
    from pipeline.geometry.normals import vertex_normals
    from pipeline.geometry.topology import boundary_loops

    v = np.array(vertices, dtype=np.float64)
    n = len(v)
    edges = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    edges = np.unique(np.sort(edges, axis=1), axis=0)
    boundary_next: dict[int, tuple[int, int]] = {}
    for loop in boundary_loops(faces):
        loop = list(loop)
        for i, x in enumerate(loop):
            boundary_next[int(x)] = (int(loop[i - 1]), int(loop[(i + 1) % len(loop)]))
    on_boundary = np.zeros(n, dtype=bool)
    on_boundary[list(boundary_next)] = True
    for _ in range(rounds):
        bad = face_min_angles_deg(v, faces) < min_angle_deg + 1.0
        if not bad.any():
            break
        moving = np.zeros(n, dtype=bool)
        moving[faces[bad].ravel()] = True
        total = np.zeros_like(v)
        count = np.zeros(n)
        np.add.at(total, edges[:, 0], v[edges[:, 1]])
        np.add.at(total, edges[:, 1], v[edges[:, 0]])
        np.add.at(count, edges.ravel(), 1.0)
        target = total / np.maximum(count, 1.0)[:, None]
        for x in np.flatnonzero(moving & on_boundary):
            p, q = boundary_next[int(x)]
            target[x] = 0.5 * (v[p] + v[q])
        normals = vertex_normals(v, faces)
        delta = target - v
        delta -= (delta * normals).sum(1, keepdims=True) * normals
        v[moving] += step * delta[moving]
    if (face_min_angles_deg(v, faces) < min_angle_deg).any():
        v = stretch_short_edges(v, faces, min_angle_deg, on_boundary, rounds, step)
    return v


def stretch_short_edges(vertices: np.ndarray, faces: np.ndarray, min_angle_deg: float, fixed: np.ndarray,
                        rounds: int = 30, step: float = 0.5) -> np.ndarray:
    """Where the neighbours' average holds a thin triangle in place (a short edge between two valence-5 vertices,
    its two triangles both thin: a hood's cloth squeezed at the neck, hoodie seed 3 with a pouch, 14 deg), lengthen
    each thin triangle's shortest edge: its two ends move apart along it, in the tangent plane, by the share that
    brings the opposite angle to ``min_angle_deg`` (+1 deg); ``fixed`` vertices (the boundary) stay."""
    from pipeline.geometry.normals import vertex_normals
    from pipeline.geometry.quality import corner_angles_deg

    v = np.array(vertices, dtype=np.float64)
    goal = np.radians(min_angle_deg + 1.0)
    for _ in range(rounds):
        angles = corner_angles_deg(v, faces)
        bad = np.flatnonzero(angles.min(axis=1) < min_angle_deg + 1.0)
        if not len(bad):
            break
        corner = np.argmin(angles[bad], axis=1)
        b = faces[bad, (corner + 1) % 3]
        c = faces[bad, (corner + 2) % 3]
        edge = v[c] - v[b]
        # a small angle grows about in proportion to the opposite edge's length
        grow = goal / np.radians(np.maximum(angles[bad, corner], 1e-3)) - 1.0
        half = 0.5 * grow[:, None] * edge
        delta, count = np.zeros_like(v), np.zeros(len(v))
        np.add.at(delta, b, -half)
        np.add.at(delta, c, half)
        np.add.at(count, np.concatenate([b, c]), 1.0)
        normals = vertex_normals(v, faces)
        delta -= (delta * normals).sum(1, keepdims=True) * normals
        move = (count > 0) & ~fixed
        v[move] += step * delta[move] / count[move, None]
    return v
