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


def clip_boundary_ears(vertices: np.ndarray, faces: np.ndarray, min_angle_deg: float) -> np.ndarray:
    """Drop bad faces that hang on the boundary by a vertex used by no other face (the loop then skips it)."""
    use_count = np.bincount(faces.ravel(), minlength=len(vertices))
    angles = corner_angles_deg(vertices, faces)
    bad = angles.min(axis=1) < min_angle_deg
    lonely = (use_count[faces] == 1).any(axis=1)
    drop = bad & lonely
    return faces[~drop] if drop.any() else faces


def _vertex_faces(faces: np.ndarray, v: int) -> np.ndarray:
    return np.flatnonzero(np.any(faces == v, axis=1))


def collapse_short_edges(
    vertices: np.ndarray, faces: np.ndarray, min_angle_deg: float, project
) -> tuple[np.ndarray, np.ndarray]:
    """Collapse the shortest edge of each bad face where that removes it without folding or pinching."""
    vertices = vertices.copy()
    angles = corner_angles_deg(vertices, faces)
    bad = np.flatnonzero(angles.min(axis=1) < min_angle_deg)
    if len(bad) == 0:
        return vertices, faces
    on_boundary = np.zeros(len(vertices), dtype=bool)
    boundary_pairs = set()
    for loop in boundary_loops(faces):
        on_boundary[loop] = True
        for i in range(len(loop)):
            a, b = int(loop[i]), int(loop[(i + 1) % len(loop)])
            boundary_pairs.add((min(a, b), max(a, b)))
    alive = np.ones(len(faces), dtype=bool)
    faces = faces.copy()
    for f in bad.tolist():
        if not alive[f]:
            continue
        tri = faces[f]
        lengths = [np.linalg.norm(vertices[tri[k]] - vertices[tri[(k + 1) % 3]]) for k in range(3)]
        k = int(np.argmin(lengths))
        u, w = int(tri[k]), int(tri[(k + 1) % 3])
        if on_boundary[u] and on_boundary[w] and (min(u, w), max(u, w)) not in boundary_pairs:
            continue  # collapsing a chord would pinch the surface
        if on_boundary[u] and not on_boundary[w]:
            u, w = w, u  # keep the boundary vertex where it is
        live = np.flatnonzero(alive)
        ring_u = set(faces[live[np.any(faces[live] == u, axis=1)]].ravel().tolist()) - {u}
        ring_w = set(faces[live[np.any(faces[live] == w, axis=1)]].ravel().tolist()) - {w}
        shared_faces = live[np.any(faces[live] == u, axis=1) & np.any(faces[live] == w, axis=1)]
        opposite = set(faces[shared_faces].ravel().tolist()) - {u, w}
        if (ring_u & ring_w) != opposite:
            continue  # link condition: the collapse would glue two sheets together
        target = vertices[w] if on_boundary[w] else 0.5 * (vertices[u] + vertices[w])
        moved = live[np.any(faces[live] == u, axis=1) & ~np.any(faces[live] == w, axis=1)]
        moved_w = live[np.any(faces[live] == w, axis=1) & ~np.any(faces[live] == u, axis=1)]
        trial = vertices.copy()
        trial[w] = target
        new_faces = faces[moved].copy()
        new_faces[new_faces == u] = w
        candidates = np.vstack([new_faces, faces[moved_w]])
        old = np.vstack([faces[moved], faces[moved_w]])
        if len(candidates) == 0:
            continue
        old_n = np.array([_normal(vertices, t) for t in old])
        new_n = np.array([_normal(trial, t) for t in candidates])
        if np.min(np.einsum("ij,ij->i", old_n, new_n)) < FLAT_COS:
            continue
        if corner_angles_deg(trial, candidates).min() < corner_angles_deg(vertices, faces[[f]]).min():
            continue
        vertices[w] = target
        faces[moved] = new_faces
        alive[shared_faces] = False
    faces = faces[alive]
    return vertices, faces


def _incident_min_angle(vertices: np.ndarray, faces: np.ndarray) -> float:
    return float(corner_angles_deg(vertices, faces).min()) if len(faces) else 180.0


def optimize_bad_vertices(vertices: np.ndarray, faces: np.ndarray, min_angle_deg: float, project) -> np.ndarray:
    """Pattern search per vertex of a bad face: try small tangential moves (boundary vertices: along the loop)
    and keep the one that most raises the smallest angle of the faces around the vertex."""
    v = vertices.copy()
    bad = np.flatnonzero(corner_angles_deg(v, faces).min(axis=1) < min_angle_deg)
    if len(bad) == 0:
        return v
    boundary_next: dict[int, tuple[int, int]] = {}
    for loop in boundary_loops(faces):
        n = len(loop)
        for i in range(n):
            boundary_next[int(loop[i])] = (int(loop[i - 1]), int(loop[(i + 1) % n]))
    for m in np.unique(faces[bad]).tolist():
        around = faces[np.any(faces == m, axis=1)]
        edges = np.linalg.norm(v[around.ravel()] - v[m], axis=1)
        step = 0.25 * float(edges[edges > 0].mean())
        if m in boundary_next:
            prev, nxt = boundary_next[m]
            tangent = v[nxt] - v[prev]
            directions = [tangent, -tangent]
        else:
            normal = np.sum([_normal(v, t) for t in around], axis=0)
            normal /= max(np.linalg.norm(normal), 1e-300)
            seed_dir = np.cross(normal, [1.0, 0.0, 0.0] if abs(normal[0]) < 0.9 else [0.0, 1.0, 0.0])
            seed_dir /= np.linalg.norm(seed_dir)
            other = np.cross(normal, seed_dir)
            directions = [np.cos(a) * seed_dir + np.sin(a) * other for a in np.linspace(0, 2 * np.pi, 12, endpoint=False)]
        directions = [d / max(np.linalg.norm(d), 1e-300) for d in directions]
        best = _incident_min_angle(v, around)
        for _ in range(6):
            improved = False
            for d in directions:
                trial = v.copy()
                trial[m] = v[m] + step * d
                if m not in boundary_next:
                    trial[m] = project(trial[m][None])[0]
                normals_ok = all(np.dot(_normal(trial, t), _normal(v, t)) > FLAT_COS for t in around)
                score = _incident_min_angle(trial, around)
                if normals_ok and score > best + 1e-6:
                    best, v, improved = score, trial, True
            if not improved:
                step *= 0.5
    return v


def repair_small_angles(
    vertices: np.ndarray, faces: np.ndarray, min_angle_deg: float, project, rounds: int = 20
) -> tuple[np.ndarray, np.ndarray]:
    """Flip and relax until every corner reaches ``min_angle_deg`` (plus a small margin) or rounds run out."""
    target = min_angle_deg + 0.5
    for _ in range(rounds):
        if corner_angles_deg(vertices, faces).min() >= target:
            break
        faces = clip_boundary_ears(vertices, faces, target)
        faces, _ = flip_bad_edges(vertices, faces, target)
        vertices = relax_bad_vertices(vertices, faces, target, project)
        vertices, faces = collapse_short_edges(vertices, faces, target, project)
        vertices = optimize_bad_vertices(vertices, faces, target, project)
    return remove_unreferenced(vertices, faces)


def remove_unreferenced(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The vertices some face uses, and the faces renumbered onto them (a collapse leaves the others behind)."""
    used = np.unique(faces)
    remap = -np.ones(len(vertices), dtype=np.int64)
    remap[used] = np.arange(len(used))
    return vertices[used], remap[faces]
