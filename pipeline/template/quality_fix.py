"""Last repairs after remeshing: the remesher leaves a handful of triangles under the 20 deg bound.

Edge flips where they raise the smaller of the two faces' smallest angles (on nearly flat pairs only, so the
shape does not change), then tangential relaxation of the bad triangles' vertices (boundary vertices slide
along their loop), re-projected onto the surface the remesher was given.
"""

from __future__ import annotations

import numpy as np

from pipeline.geometry.quality import corner_angles_deg
from pipeline.geometry.topology import boundary_loops

FLAT_COS = 0.9
"""Only flip an edge whose two faces' normals agree this well (flipping a crease would change the shape)."""


def _normal(vertices: np.ndarray, tri) -> np.ndarray:
    a, b, c = vertices[tri[0]], vertices[tri[1]], vertices[tri[2]]
    n = np.cross(b - a, c - a)
    return n / max(np.linalg.norm(n), 1e-300)


def _min_angle(vertices: np.ndarray, tri) -> float:
    return float(corner_angles_deg(vertices, np.asarray([tri])).min())


def _edge_faces(faces: np.ndarray) -> dict[tuple[int, int], list[int]]:
    table: dict[tuple[int, int], list[int]] = {}
    for f, tri in enumerate(faces.tolist()):
        for k in range(3):
            a, b = tri[k], tri[(k + 1) % 3]
            table.setdefault((a, b) if a < b else (b, a), []).append(f)
    return table


def flip_bad_edges(vertices: np.ndarray, faces: np.ndarray, min_angle_deg: float) -> tuple[np.ndarray, int]:
    """One pass of angle-improving flips around faces under ``min_angle_deg``; returns (faces, flips made)."""
    faces = faces.copy()
    bad = np.flatnonzero(corner_angles_deg(vertices, faces).min(axis=1) < min_angle_deg)
    if len(bad) == 0:
        return faces, 0
    table = _edge_faces(faces)
    touched: set[int] = set()
    flips = 0
    for f in bad.tolist():
        if f in touched:
            continue
        tri = faces[f].tolist()
        for k in range(3):
            a, b = tri[k], tri[(k + 1) % 3]
            pair = table.get((a, b) if a < b else (b, a), [])
            if len(pair) != 2:
                continue
            g = pair[0] if pair[1] == f else pair[1]
            if g in touched:
                continue
            c = tri[(k + 2) % 3]
            other = faces[g].tolist()
            d = next(v for v in other if v != a and v != b)
            if ((c, d) if c < d else (d, c)) in table:
                continue
            if np.dot(_normal(vertices, tri), _normal(vertices, other)) < FLAT_COS:
                continue
            new_1, new_2 = [c, a, d], [d, b, c]
            n_old = _normal(vertices, tri)
            if np.dot(_normal(vertices, new_1), n_old) < FLAT_COS or np.dot(_normal(vertices, new_2), n_old) < FLAT_COS:
                continue
            before = min(_min_angle(vertices, tri), _min_angle(vertices, other))
            after = min(_min_angle(vertices, new_1), _min_angle(vertices, new_2))
            if after <= before + 1e-6:
                continue
            faces[f], faces[g] = new_1, new_2
            touched.update((f, g))
            flips += 1
            break
    return faces, flips


def relax_bad_vertices(
    vertices: np.ndarray, faces: np.ndarray, min_angle_deg: float, project
) -> np.ndarray:
    """Move the vertices of faces under ``min_angle_deg`` halfway to their neighbours' centroid, tangentially."""
    angles = corner_angles_deg(vertices, faces)
    bad = np.flatnonzero(angles.min(axis=1) < min_angle_deg)
    if len(bad) == 0:
        return vertices
    v = vertices.copy()
    movers = np.unique(faces[bad])
    boundary_next: dict[int, tuple[int, int]] = {}
    for loop in boundary_loops(faces):
        n = len(loop)
        for i in range(n):
            boundary_next[int(loop[i])] = (int(loop[i - 1]), int(loop[(i + 1) % n]))
    neighbours: dict[int, set[int]] = {int(m): set() for m in movers}
    for tri in faces.tolist():
        for k in range(3):
            if tri[k] in neighbours:
                neighbours[tri[k]].update((tri[(k + 1) % 3], tri[(k + 2) % 3]))
    interior_moved = []
    for m, ring in neighbours.items():
        if m in boundary_next:
            prev, nxt = boundary_next[m]
            chord = v[nxt] - v[prev]
            chord /= max(np.linalg.norm(chord), 1e-300)
            target = 0.5 * (v[prev] + v[nxt])
            v[m] = v[m] + 0.5 * np.dot(target - v[m], chord) * chord
            continue
        ring_pts = vertices[list(ring)]
        target = ring_pts.mean(axis=0)
        normal = np.zeros(3)
        for tri in faces[np.any(faces == m, axis=1)]:
            normal += _normal(vertices, tri)
        normal /= max(np.linalg.norm(normal), 1e-300)
        step = target - vertices[m]
        v[m] = vertices[m] + 0.5 * (step - np.dot(step, normal) * normal)
        interior_moved.append(m)
    if interior_moved:
        v[interior_moved] = project(v[interior_moved])
    return v


def repair_small_angles(
    vertices: np.ndarray, faces: np.ndarray, min_angle_deg: float, project, rounds: int = 12
) -> tuple[np.ndarray, np.ndarray]:
    """Flip and relax until every corner reaches ``min_angle_deg`` (plus a small margin) or rounds run out."""
    target = min_angle_deg + 0.5
    for _ in range(rounds):
        if corner_angles_deg(vertices, faces).min() >= target:
            break
        faces, _ = flip_bad_edges(vertices, faces, target)
        vertices = relax_bad_vertices(vertices, faces, target, project)
    return vertices, faces
