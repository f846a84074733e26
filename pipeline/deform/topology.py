"""Connectivity the deformer's losses need, built once per mesh (like nvdiffrast's topology helper) and reused.

Everything here depends on faces only, except the cotangent weights, which are frozen from the starting shape
so the regulariser stays a fixed quadratic form during optimisation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from pipeline.geometry import boundary_loops


@dataclass(frozen=True)
class MeshTopology:
    """Index arrays of one triangle mesh.

    Attributes:
        faces: ``[F, 3]`` int64 vertex indices.
        edges: ``[E, 2]`` int64 unique undirected edges (smaller index first).
        face_pairs: ``[P, 2]`` int64 faces sharing an interior edge.
        boundary_loops: ordered vertex loops, one int64 array each.
        boundary_vertex: ``[V]`` bool, vertex lies on an opening.
    """

    faces: torch.Tensor
    edges: torch.Tensor
    face_pairs: torch.Tensor
    boundary_loops: tuple[np.ndarray, ...]
    boundary_vertex: torch.Tensor

    @property
    def vertex_count(self) -> int:
        return int(self.boundary_vertex.shape[0])


def _edge_faces(faces: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unique edges ``[E, 2]``, the face of every directed half-edge ``[3F]`` and each half-edge's edge id ``[3F]``."""
    half = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]], axis=0)
    half_face = np.tile(np.arange(len(faces)), 3)
    undirected = np.sort(half, axis=1)
    edges, edge_id = np.unique(undirected, axis=0, return_inverse=True)
    return edges, half_face, edge_id.reshape(-1)


def build_topology(faces: np.ndarray, vertex_count: int) -> MeshTopology:
    """Topology of ``faces`` ``[F, 3]`` over ``vertex_count`` vertices."""
    faces = np.asarray(faces, dtype=np.int64)
    edges, half_face, edge_id = _edge_faces(faces)
    order = np.argsort(edge_id, kind="stable")
    sorted_ids = edge_id[order]
    counts = np.bincount(edge_id, minlength=len(edges))
    if counts.max(initial=0) > 2:
        raise ValueError("mesh is not manifold: an edge is shared by more than two faces")
    first = np.searchsorted(sorted_ids, np.nonzero(counts == 2)[0])
    face_pairs = np.stack([half_face[order[first]], half_face[order[first + 1]]], axis=1)
    loops = tuple(boundary_loops(faces))
    boundary = np.zeros(vertex_count, dtype=bool)
    for loop in loops:
        boundary[loop] = True
    return MeshTopology(
        faces=torch.from_numpy(faces),
        edges=torch.from_numpy(edges.astype(np.int64)),
        face_pairs=torch.from_numpy(face_pairs.astype(np.int64)),
        boundary_loops=loops,
        boundary_vertex=torch.from_numpy(boundary),
    )
