"""The mesh being deformed: positions in the unit frame, faces, labelled openings, and the operators built on them."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import torch

from pipeline.deform.regularizers import LaplacianKind, laplacian_matrix
from pipeline.deform.remesh import mean_edge_length, remesh_keep_openings, repair_angles, transfer_loop_labels
from pipeline.deform.render_ops import EdgeTopology, edge_topology
from pipeline.deform.topology import MeshTopology, build_topology


def edge_length_for_vertices(verts: np.ndarray, faces: np.ndarray, vertex_count: int) -> float:
    """Edge length at which equilateral triangles tile the surface with about ``vertex_count`` vertices
    (two faces per vertex: area = 2 V * sqrt(3) / 4 * h^2)."""
    a, b, c = verts[faces[:, 0]], verts[faces[:, 1]], verts[faces[:, 2]]
    area = 0.5 * float(np.linalg.norm(np.cross(b - a, c - a), axis=1).sum())
    return float(np.sqrt(2.0 * area / (np.sqrt(3.0) * vertex_count)))


@dataclass
class DeformMesh:
    """A garment mesh under optimisation.

    Attributes:
        verts: ``[V, 3]`` float64 unit-frame positions.
        faces: ``[F, 3]`` int64.
        openings: label -> ordered vertex indices of that boundary loop.
        laplacian_kind: which Laplacian weights the regulariser uses.
    """

    verts: np.ndarray
    faces: np.ndarray
    openings: dict[str, np.ndarray]
    laplacian_kind: LaplacianKind = "uniform"
    topology: MeshTopology = field(init=False)
    laplacian: torch.Tensor = field(init=False)
    edges: EdgeTopology = field(init=False)

    def __post_init__(self) -> None:
        self.topology = build_topology(self.faces, len(self.verts))
        self.edges = edge_topology(self.topology.faces)
        self.laplacian = laplacian_matrix(self.verts, self.topology, self.laplacian_kind).float()

    @property
    def faces_torch(self) -> torch.Tensor:
        return self.topology.faces

    def with_verts(self, verts: np.ndarray) -> "DeformMesh":
        """Same connectivity, new positions (operators rebuilt: cotangent weights follow the shape)."""
        return DeformMesh(np.asarray(verts, dtype=np.float64), self.faces, self.openings, self.laplacian_kind)

    def remeshed(self, edge_factor: float, max_vertices: int | None = None) -> "DeformMesh":
        """Isotropic remesh to ``edge_factor`` x the mean edge, openings kept and relabelled.

        With ``max_vertices``, the target edge is never shorter than the one that gives about that many vertices.
        """
        target = edge_factor * mean_edge_length(self.verts, self.faces)
        if max_vertices:
            target = max(target, edge_length_for_vertices(self.verts, self.faces, max_vertices))
        new_v, new_f = remesh_keep_openings(self.verts, self.faces, target)
        labels = transfer_loop_labels(self.verts, self.openings, new_v, new_f)
        return DeformMesh(new_v, new_f, labels, self.laplacian_kind)

    def angle_repaired(self, min_angle_deg: float) -> "DeformMesh":
        """Slivers repaired in place (flips, relaxation on the surface, collapses), openings relabelled."""
        new_v, new_f = repair_angles(self.verts, self.faces, min_angle_deg)
        labels = transfer_loop_labels(self.verts, self.openings, new_v, new_f)
        return DeformMesh(new_v, new_f, labels, self.laplacian_kind)
