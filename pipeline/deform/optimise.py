"""Adam on vertex offsets, with the fine stage's rule that only vertices seen in the step's views move."""

from __future__ import annotations

import numpy as np
import torch

from pipeline.deform.mesh_state import DeformMesh


class VertexOffsets:
    """Learnable offsets ``[V, 3]`` added to a mesh's unit-frame positions, stepped by Adam."""

    def __init__(self, mesh: DeformMesh, lr: float) -> None:
        self.base = torch.tensor(mesh.verts, dtype=torch.float32)
        self.offsets = torch.zeros_like(self.base, requires_grad=True)
        self.optimizer = torch.optim.Adam([self.offsets], lr=lr)

    def positions(self) -> torch.Tensor:
        """Current unit-frame positions ``[V, 3]`` (differentiable w.r.t. the offsets)."""
        return self.base + self.offsets

    def step(self, moving: torch.Tensor | None = None) -> None:
        """One Adam step; with ``moving`` ``[V]`` bool, every other vertex is held where it was."""
        if moving is None:
            self.optimizer.step()
        else:
            held = self.offsets.detach()[~moving].clone()
            if self.offsets.grad is not None:
                self.offsets.grad[~moving] = 0.0
            self.optimizer.step()
            with torch.no_grad():
                self.offsets[~moving] = held
        self.optimizer.zero_grad(set_to_none=True)

    def current_verts(self) -> np.ndarray:
        """``[V, 3]`` float64 positions now."""
        return self.positions().detach().double().numpy()


def visible_vertices(face_id: torch.Tensor, faces: torch.Tensor, vertex_count: int) -> torch.Tensor:
    """``[V]`` bool: vertices of any face that covers a pixel in ``face_id`` ``[B, H, W]``."""
    seen_faces = torch.unique(face_id[face_id >= 0])
    moving = torch.zeros(vertex_count, dtype=torch.bool)
    moving[faces[seen_faces].reshape(-1)] = True
    return moving
