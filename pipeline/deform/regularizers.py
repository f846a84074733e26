"""Surface regularisers of the deformer (paper §3.3, Eq. 2, after Worchel et al. 2022).

Both keep the template's smoothness while the image losses pull at it: normal consistency penalises bends between
neighbouring faces (by default, bends away from those the stage's starting mesh has), the Laplacian penalises each
vertex's offset from its neighbours' average.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import torch

from pipeline.deform.topology import MeshTopology

LaplacianKind = Literal["uniform", "cotangent"]

_MIN_COT_WEIGHT = 1e-4
"""Obtuse corners give negative cotangents; clamping keeps the operator a smoothing one."""


def face_normals(verts: torch.Tensor, faces: torch.Tensor) -> torch.Tensor:
    """Unit face normals ``[F, 3]`` of ``verts`` ``[V, 3]``, ``faces`` ``[F, 3]`` (counter-clockwise = outward)."""
    a, b, c = verts[faces[:, 0]], verts[faces[:, 1]], verts[faces[:, 2]]
    n = torch.linalg.cross(b - a, c - a, dim=-1)
    return n / n.norm(dim=-1, keepdim=True).clamp_min(1e-12)


def normal_consistency_loss(verts: torch.Tensor, topo: MeshTopology, rest: torch.Tensor | None = None) -> torch.Tensor:
    """Mean over adjacent face pairs of ``(1 - n_j · n_k)^2`` (paper Eq. 2, left); with ``rest`` (positions of the
    same mesh), of ``(c_rest - n_j · n_k)^2``: each pair's bend measured from the bend it has at rest.

    The paper's form flattens every bend, which suits a smooth template; a sewn one has bends that are the
    garment (pressed pleats, a hem's turn, a collar's fold), and the flat form irons them out."""
    cos = _pair_cosines(verts, topo)
    target = 1.0 if rest is None else _pair_cosines(rest, topo).detach()
    return ((target - cos) ** 2).mean()


def _pair_cosines(verts: torch.Tensor, topo: MeshTopology) -> torch.Tensor:
    n = face_normals(verts, topo.faces)
    return (n[topo.face_pairs[:, 0]] * n[topo.face_pairs[:, 1]]).sum(-1)


def _neighbour_weights(
    verts: np.ndarray, topo: MeshTopology, kind: LaplacianKind
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Directed (row, col, weight) triplets of the neighbour average; opening vertices see only their loop."""
    edges = topo.edges.numpy()
    if kind == "uniform":
        weight = np.ones(len(edges))
    elif kind == "cotangent":
        weight = _cotangent_edge_weights(verts, topo.faces.numpy(), edges)
    else:
        raise ValueError(f"laplacian kind: expected 'uniform' or 'cotangent', got {kind!r}")
    rows = np.concatenate([edges[:, 0], edges[:, 1]])
    cols = np.concatenate([edges[:, 1], edges[:, 0]])
    w = np.concatenate([weight, weight])
    on_boundary = topo.boundary_vertex.numpy()
    # An opening vertex averaged with interior neighbours is pulled inwards, so openings would shrink under the
    # reference's large Laplacian weight; averaged along its loop only, it stays smooth without shrinking.
    loop_pairs: set[tuple[int, int]] = set()
    for loop in topo.boundary_loops:
        nxt = np.roll(loop, -1)
        loop_pairs.update(zip(loop.tolist(), nxt.tolist()))
        loop_pairs.update(zip(nxt.tolist(), loop.tolist()))
    along_loop = np.fromiter(((r, c) in loop_pairs for r, c in zip(rows.tolist(), cols.tolist())), bool, len(rows))
    keep = ~on_boundary[rows] | along_loop
    if kind == "cotangent":
        w = np.where(on_boundary[rows], 1.0, w)
    return rows[keep], cols[keep], w[keep]


def _cotangent_edge_weights(verts: np.ndarray, faces: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Half the sum of cotangents of the corners opposite each edge ``[E]``, clamped positive."""
    lookup = {(int(a), int(b)): i for i, (a, b) in enumerate(edges)}
    weight = np.zeros(len(edges))
    for corner in range(3):
        i, j, k = faces[:, corner], faces[:, (corner + 1) % 3], faces[:, (corner + 2) % 3]
        u, v = verts[j] - verts[i], verts[k] - verts[i]
        cot = (u * v).sum(1) / np.linalg.norm(np.cross(u, v), axis=1).clip(1e-12)
        lo, hi = np.minimum(j, k), np.maximum(j, k)
        ids = np.array([lookup[(int(a), int(b))] for a, b in zip(lo, hi)], dtype=np.int64)
        np.add.at(weight, ids, 0.5 * cot)
    return np.maximum(weight, _MIN_COT_WEIGHT)


def laplacian_matrix(verts: np.ndarray, topo: MeshTopology, kind: LaplacianKind = "uniform") -> torch.Tensor:
    """Sparse ``[V, V]`` operator ``L`` with ``(L v)_i = v_i - weighted mean of v_i's neighbours``.

    Args:
        verts: ``[V, 3]`` positions the cotangent weights are frozen from (unused for ``uniform``).
        topo: the mesh's topology.
        kind: ``uniform`` (umbrella) or ``cotangent`` weights.
    """
    n = topo.vertex_count
    rows, cols, w = _neighbour_weights(np.asarray(verts, dtype=np.float64), topo, kind)
    row_sum = np.bincount(rows, weights=w, minlength=n)
    isolated = row_sum == 0
    off = -w / row_sum[rows]
    diag = np.where(isolated, 0.0, 1.0)
    idx = np.concatenate([np.stack([rows, cols]), np.stack([np.arange(n), np.arange(n)])], axis=1)
    val = np.concatenate([off, diag])
    matrix = torch.sparse_coo_tensor(torch.from_numpy(idx), torch.from_numpy(val), (n, n), check_invariants=False)
    return matrix.coalesce()


def laplacian_loss(verts: torch.Tensor, laplacian: torch.Tensor) -> torch.Tensor:
    """Mean squared Laplacian coordinate ``mean_i ||(L v)_i||^2`` of ``verts`` ``[V, 3]``.

    The paper writes the edge form of Eq. 2; its reference code (neural deferred shading) uses this
    differential-coordinate form, which penalises bending rather than size, so a garment is not shrunk.
    """
    delta = torch.sparse.mm(laplacian.to(verts.dtype), verts)
    return (delta**2).sum(-1).mean()
