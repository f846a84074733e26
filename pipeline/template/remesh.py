"""Isotropic remeshing of an open garment surface, boundary included (gpytoolbox's Botsch-Kobbelt remesher).

gpytoolbox keeps an open mesh's boundary vertices where they are, so the irregular loops left by the cuts would
survive as slivers. We glue the surface to a reversed copy of itself along its boundary (a closed, flat
"pillow"), mark the glued boundary as feature edges, which the remesher splits, collapses and slides along,
remesh, then take the pillow apart again at the fold, where neighbouring faces face opposite ways.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from pipeline.geometry.topology import boundary_loops, directed_edges, unique_pairs
from pipeline.template.cut import remove_unreferenced

FOLD_COS = 0.0
"""Neighbouring faces whose normals' cosine is below this are on opposite sheets of the pillow."""


def _face_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    tri = vertices[faces]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)


def _split_face(tri: list[int], mids: list[int | None]) -> list[list[int]]:
    """Split one face at the midpoints of some of its edges (``mids[k]`` on edge k -> k+1), keeping orientation."""
    count = sum(m is not None for m in mids)
    if count == 0:
        return [tri]
    if count == 3:
        (a, b, c), (ab, bc, ca) = tri, mids
        return [[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]
    if count == 1:
        k = next(k for k in range(3) if mids[k] is not None)
        a, b, c = tri[k], tri[(k + 1) % 3], tri[(k + 2) % 3]
        return [[a, mids[k], c], [mids[k], b, c]]
    k = next(k for k in range(3) if mids[k] is not None and mids[(k + 1) % 3] is not None)
    a, b, c = tri[k], tri[(k + 1) % 3], tri[(k + 2) % 3]
    m1, m2 = mids[k], mids[(k + 1) % 3]
    return [[m1, b, m2], [a, m1, m2], [a, m2, c]]


def split_chords(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Split interior edges whose two ends are both on the boundary (they would be doubled by the glue)."""
    loops = boundary_loops(faces)
    on_boundary = np.zeros(len(vertices), dtype=bool)
    for loop in loops:
        on_boundary[loop] = True
    half = directed_edges(faces)
    und = np.sort(half, axis=1)
    edges, counts = unique_pairs(und, return_counts=True)
    chords = edges[(counts == 2) & on_boundary[edges[:, 0]] & on_boundary[edges[:, 1]]]
    if len(chords) == 0:
        return vertices, faces
    midpoint = {tuple(e): len(vertices) + i for i, e in enumerate(chords.tolist())}
    new_vertices = np.vstack([vertices, 0.5 * (vertices[chords[:, 0]] + vertices[chords[:, 1]])])
    out = []
    for tri in faces.tolist():
        mids = [midpoint.get(tuple(sorted((tri[k], tri[(k + 1) % 3])))) for k in range(3)]
        out += _split_face(tri, mids)
    return new_vertices, np.asarray(out, dtype=np.int64)


def glue_pillow(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Close an open surface with a reversed copy sharing its boundary; returns (V, F, boundary edges [B, 2])."""
    loops = boundary_loops(faces)
    boundary = np.unique(np.concatenate(loops)) if loops else np.zeros(0, dtype=np.int64)
    interior = np.setdiff1d(np.arange(len(vertices)), boundary)
    twin = np.arange(len(vertices))
    twin[interior] = len(vertices) + np.arange(len(interior))
    pillow_v = np.vstack([vertices, vertices[interior]])
    pillow_f = np.vstack([faces, twin[faces][:, ::-1]])
    edges = np.array([[loop[i], loop[(i + 1) % len(loop)]] for loop in loops for i in range(len(loop))])
    return pillow_v, pillow_f, edges.reshape(-1, 2)


def split_pillow(vertices: np.ndarray, faces: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """Separate the sheets of a remeshed pillow: faces joined only across edges that are not folds."""
    normals = _face_normals(vertices, faces)
    und = np.sort(directed_edges(faces), axis=1)
    face_of = np.repeat(np.arange(len(faces)), 3)
    order = np.lexsort((und[:, 1], und[:, 0]))
    und, face_of = und[order], face_of[order]
    same = np.all(und[1:] == und[:-1], axis=1)
    f1, f2 = face_of[:-1][same], face_of[1:][same]
    smooth = np.einsum("ij,ij->i", normals[f1], normals[f2]) > FOLD_COS
    n = len(faces)
    graph = coo_matrix((np.ones(int(smooth.sum())), (f1[smooth], f2[smooth])), shape=(n, n))
    count, labels = connected_components(graph, directed=False)
    sheets = [remove_unreferenced(vertices, faces[labels == k]) for k in range(count)]
    return sorted(sheets, key=lambda s: -len(s[1]))


def remesh_open_surface(
    vertices: np.ndarray, faces: np.ndarray, edge_length_m: float, iterations: int
) -> tuple[np.ndarray, np.ndarray]:
    """Remesh to ``edge_length_m`` (boundary resampled too); returns the sheet facing like the input."""
    import gpytoolbox

    vertices, faces = split_chords(vertices, faces)
    pillow_v, pillow_f, feature = glue_pillow(vertices, faces)
    out_v, out_f = gpytoolbox.remesh_botsch(
        pillow_v,
        pillow_f.astype(np.int32),
        i=iterations,
        h=float(edge_length_m),
        project=True,
        feature_edges=feature.astype(np.int32),
    )
    sheets = split_pillow(np.asarray(out_v, dtype=np.float64), np.asarray(out_f, dtype=np.int64))
    return sheets[0]
