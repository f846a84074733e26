"""Topology checks on triangle meshes: edges, boundary loops, components, 2-manifoldness with boundary."""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components


def unique_pairs(pairs: np.ndarray, return_inverse: bool = False, return_counts: bool = False):
    """``np.unique(pairs, axis=0)`` for non-negative integer pairs [N, 2], through one int64 key per row (much
    faster than numpy's row-wise unique). Returns the unique pairs, then the inverse and counts if asked."""
    pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    base = int(pairs.max()) + 1 if len(pairs) else 1
    keys, inverse, counts = np.unique(pairs[:, 0] * base + pairs[:, 1], return_inverse=True, return_counts=True)
    out = [np.stack([keys // base, keys % base], axis=1)]
    if return_inverse:
        out.append(inverse.reshape(-1))
    if return_counts:
        out.append(counts)
    return out[0] if len(out) == 1 else tuple(out)


def directed_edges(faces: np.ndarray) -> np.ndarray:
    """Half-edges [3F, 2] (a -> b) of ``faces`` [F, 3], face f's edges at rows 3f .. 3f+2."""
    faces = np.asarray(faces, dtype=np.int64)
    return np.stack([faces, np.roll(faces, -1, axis=1)], axis=-1).reshape(-1, 2)


def edge_face_counts(faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Undirected edges [E, 2] (sorted pairs) and how many faces use each [E]."""
    und = np.sort(directed_edges(faces), axis=1)
    edges, counts = unique_pairs(und, return_counts=True)
    return edges, counts


def boundary_edges(faces: np.ndarray) -> np.ndarray:
    """Directed boundary half-edges [B, 2], oriented as their one face walks them."""
    half = directed_edges(faces)
    und = np.sort(half, axis=1)
    _, inverse, counts = unique_pairs(und, return_inverse=True, return_counts=True)
    return half[counts[inverse] == 1]


def boundary_loops(faces: np.ndarray) -> list[np.ndarray]:
    """Ordered vertex loops [L_i] of the mesh boundary, each walked in its faces' orientation.

    Raises ValueError where the boundary is not a set of simple loops (a vertex with two outgoing
    boundary half-edges), which only happens on a non-manifold mesh.
    """
    half = boundary_edges(faces)
    if len(half) == 0:
        return []
    nxt: dict[int, int] = {}
    for a, b in half.tolist():
        if a in nxt:
            raise ValueError(f"boundary vertex {a} starts two boundary edges: the boundary is not simple")
        nxt[a] = b
    loops = []
    seen: set[int] = set()
    for start in sorted(nxt):
        if start in seen:
            continue
        loop = [start]
        seen.add(start)
        v = nxt[start]
        while v != start:
            if v in seen or v not in nxt:
                raise ValueError("boundary edges do not close into simple loops")
            loop.append(v)
            seen.add(v)
            v = nxt[v]
        loops.append(np.asarray(loop, dtype=np.int64))
    return loops


def connected_component_labels(faces: np.ndarray, vertex_count: int | None = None) -> np.ndarray:
    """Component label per face [F] (faces sharing an edge are connected)."""
    faces = np.asarray(faces, dtype=np.int64)
    f_count = len(faces)
    und = np.sort(directed_edges(faces), axis=1)
    _, inverse = unique_pairs(und, return_inverse=True)
    face_of = np.repeat(np.arange(f_count), 3)
    order = np.argsort(inverse, kind="stable")
    inv_sorted = inverse[order]
    same = inv_sorted[1:] == inv_sorted[:-1]
    a, b = face_of[order][:-1][same], face_of[order][1:][same]
    graph = coo_matrix((np.ones(len(a)), (a, b)), shape=(f_count, f_count))
    _, labels = connected_components(graph, directed=False)
    return labels


def _vertices_are_single_fans(faces: np.ndarray, vertex_count: int) -> bool:
    """Each used vertex's faces form one edge-connected fan (no 'bow-tie' vertices)."""
    faces = np.asarray(faces, dtype=np.int64)
    # corner c of face f at vertex v; two corners of v are linked when their faces share an edge through v
    half = directed_edges(faces)
    f_of = np.repeat(np.arange(len(faces)), 3)
    # each half-edge (a, b) of face f links the corner (f, a) and (f, b) to the other face using edge {a, b}
    und = np.sort(half, axis=1)
    _, inverse, counts = unique_pairs(und, return_inverse=True, return_counts=True)
    order = np.argsort(inverse, kind="stable")
    inv_sorted = inverse[order]
    pair = inv_sorted[1:] == inv_sorted[:-1]
    f1, f2 = f_of[order][:-1][pair], f_of[order][1:][pair]
    e = und[order][:-1][pair]
    # node id for corner (face, vertex): index into faces.ravel()
    def corner(fa, v):
        local = np.argmax(faces[fa] == v[:, None], axis=1)
        return fa * 3 + local
    rows, cols = [], []
    for k in range(2):
        v = e[:, k]
        rows.append(corner(f1, v))
        cols.append(corner(f2, v))
    rows, cols = np.concatenate(rows), np.concatenate(cols)
    n = faces.size
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n))
    _, corner_label = connected_components(graph, directed=False)
    fans_per_vertex = np.zeros(vertex_count, dtype=np.int64)
    vertex_of_corner = faces.ravel()
    pairs = unique_pairs(np.stack([vertex_of_corner, corner_label], axis=1))
    np.add.at(fans_per_vertex, pairs[:, 0], 1)
    return bool(np.all(fans_per_vertex <= 1))


def manifold_report(vertices: np.ndarray, faces: np.ndarray) -> dict[str, int | bool]:
    """Counts behind ``is_connected_manifold_with_boundary``: components, non-manifold edges, orientation, fans."""
    faces = np.asarray(faces, dtype=np.int64)
    vertex_count = len(vertices)
    _, counts = edge_face_counts(faces)
    half = directed_edges(faces)
    _, half_counts = unique_pairs(half, return_counts=True)
    labels = connected_component_labels(faces)
    used = np.zeros(vertex_count, dtype=bool)
    used[faces.ravel()] = True
    return {
        "components": int(labels.max() + 1) if len(faces) else 0,
        "non_manifold_edges": int(np.sum(counts > 2)),
        "boundary_edges": int(np.sum(counts == 1)),
        "misoriented_edges": int(np.sum(half_counts > 1)),
        "unused_vertices": int(np.sum(~used)),
        "single_fan_vertices": _vertices_are_single_fans(faces, vertex_count),
    }


def is_connected_manifold_with_boundary(vertices: np.ndarray, faces: np.ndarray) -> bool:
    """True when the mesh is one connected, consistently oriented 2-manifold that has a (non-empty) boundary."""
    r = manifold_report(vertices, faces)
    return (
        r["components"] == 1
        and r["non_manifold_edges"] == 0
        and r["misoriented_edges"] == 0
        and r["unused_vertices"] == 0
        and bool(r["single_fan_vertices"])
        and r["boundary_edges"] > 0
    )
