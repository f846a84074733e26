"""Cutting openings into a closed garment surface along the zero set of a scalar function.

The cut re-triangulates the faces the zero line crosses (one new vertex per crossed edge, shared by the faces on
both sides), so the surface stays connected; the caller then removes faces on the positive side, either all of
them (a hem plane) or only the pieces that hold a seed point (the arm beyond a sleeve end, the head above a
neckline), which leaves exactly one boundary loop per opening.
"""

from __future__ import annotations

import numpy as np

from pipeline.geometry.topology import connected_component_labels, unique_pairs

SNAP_FRACTION = 0.15
"""A crossing this close (fraction of the edge) to a vertex moves that vertex onto the zero line instead, so the
cut makes no sliver triangles."""


def _snap_near_zero(vertices: np.ndarray, faces: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Move vertices that sit just beside the zero line onto it (value 0, position at the crossing)."""
    vertices = vertices.copy()
    values = values.copy()
    edges = unique_pairs(np.sort(np.stack([faces, np.roll(faces, -1, 1)], -1).reshape(-1, 2), 1))
    a, b = edges[:, 0], edges[:, 1]
    crossing = (values[a] > 0) != (values[b] > 0)
    a, b = a[crossing], b[crossing]
    t = values[a] / (values[a] - values[b])
    for near, far, frac in ((a, b, t), (b, a, 1 - t)):
        close = frac < SNAP_FRACTION
        # the closest crossing per vertex wins so each snapped vertex moves once
        order = np.argsort(frac[close])
        v_near, v_far, f_close = near[close][order], far[close][order], frac[close][order]
        _, first = np.unique(v_near, return_index=True)
        v_near, v_far, f_close = v_near[first], v_far[first], f_close[first]
        keep = values[v_near] != 0
        v_near, v_far, f_close = v_near[keep], v_far[keep], f_close[keep]
        vertices[v_near] = vertices[v_near] + f_close[:, None] * (vertices[v_far] - vertices[v_near])
        values[v_near] = 0.0
    return vertices, values


def split_along_zero(
    vertices: np.ndarray, faces: np.ndarray, values: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Re-triangulate so the zero line of ``values`` [V] runs along edges.

    Returns (vertices [V', 3], faces [F', 3], side [F']) with side +1 for faces where values > 0, -1 elsewhere.
    Vertices with value exactly 0 lie on the line.
    """
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    vertices, values = _snap_near_zero(vertices, faces, np.asarray(values, dtype=np.float64))
    sign = np.where(values > 0, 1, np.where(values < 0, -1, 0))
    fs = sign[faces]
    crossed = np.any(fs > 0, axis=1) & np.any(fs < 0, axis=1)

    new_points: list[np.ndarray] = []
    edge_vertex: dict[tuple[int, int], int] = {}

    def crossing_vertex(i: int, j: int) -> int:
        key = (i, j) if i < j else (j, i)
        if key not in edge_vertex:
            t = values[i] / (values[i] - values[j])
            new_points.append(vertices[i] + t * (vertices[j] - vertices[i]))
            edge_vertex[key] = len(vertices) + len(new_points) - 1
        return edge_vertex[key]

    out_faces: list[list[int]] = []
    out_side: list[int] = []
    for f in np.flatnonzero(crossed):
        tri = faces[f].tolist()
        s = fs[f].tolist()
        # rotate so corner 0 is the one alone on its side (or the zero corner when one corner is on the line)
        if 0 in s:
            k = s.index(0)
            tri = tri[k:] + tri[:k]
            s = s[k:] + s[:k]
            m = crossing_vertex(tri[1], tri[2])
            out_faces += [[tri[0], tri[1], m], [tri[0], m, tri[2]]]
            out_side += [s[1], s[2]]
            continue
        lone = next(k for k in range(3) if s[k] != s[(k + 1) % 3] and s[k] != s[(k + 2) % 3])
        tri = tri[lone:] + tri[:lone]
        s = s[lone:] + s[:lone]
        m1 = crossing_vertex(tri[0], tri[1])
        m2 = crossing_vertex(tri[0], tri[2])
        out_faces += [[tri[0], m1, m2], [m1, tri[1], tri[2]], [m1, tri[2], m2]]
        out_side += [s[0], s[1], s[1]]
    keep = faces[~crossed]
    keep_side = np.where(fs[~crossed].sum(axis=1) > 0, 1, -1)
    all_vertices = np.vstack([vertices, np.asarray(new_points).reshape(-1, 3)])
    all_faces = np.vstack([keep, np.asarray(out_faces, dtype=np.int64).reshape(-1, 3)])
    all_side = np.concatenate([keep_side, np.asarray(out_side, dtype=np.int64)])
    return all_vertices, all_faces, all_side


def remove_unreferenced(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    used = np.unique(faces)
    remap = -np.ones(len(vertices), dtype=np.int64)
    remap[used] = np.arange(len(used))
    return vertices[used], remap[faces]


def cut_away(
    vertices: np.ndarray,
    faces: np.ndarray,
    values: np.ndarray,
    seeds: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Cut along values = 0 and drop the positive side: all of it (``seeds`` None) or only its connected pieces
    holding the face nearest to each seed point [S, 3]."""
    v, f, side = split_along_zero(vertices, faces, values)
    positive = np.flatnonzero(side > 0)
    if len(positive) == 0:
        return remove_unreferenced(v, f)
    if seeds is None:
        drop = positive
    else:
        labels = connected_component_labels(f[positive])
        centroids = v[f[positive]].mean(axis=1)
        hit = set()
        for seed in np.atleast_2d(seeds):
            hit.add(int(labels[np.argmin(np.linalg.norm(centroids - seed, axis=1))]))
        drop = positive[np.isin(labels, list(hit))]
    mask = np.ones(len(f), dtype=bool)
    mask[drop] = False
    return remove_unreferenced(v, f[mask])


def largest_piece(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The connected piece with the most faces."""
    labels = connected_component_labels(faces)
    biggest = np.argmax(np.bincount(labels))
    return remove_unreferenced(vertices, faces[labels == biggest])
