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

    def displacement(self) -> torch.Tensor:
        """``[V, 3]`` positions minus the starting mesh's (differentiable), what the Laplacian regulariser reads."""
        return self.offsets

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


class _Solve(torch.autograd.Function):
    """``x = M^-1 u`` for a fixed symmetric positive definite ``M`` (factorised once); backward ``M^-1 g``."""

    @staticmethod
    def forward(ctx, u: torch.Tensor, solve) -> torch.Tensor:  # type: ignore[override]
        ctx.solve = solve
        return torch.from_numpy(solve(u.detach().double().numpy())).to(u.dtype)

    @staticmethod
    def backward(ctx, grad: torch.Tensor):  # type: ignore[override]
        return torch.from_numpy(ctx.solve(grad.detach().double().numpy())).to(grad.dtype), None


class SmoothedOffsets(VertexOffsets):
    """Vertex offsets optimised in the smoothed parametrisation ``u = (I + lambda L) offsets`` (Nicolet et al.
    2021, "Large Steps in Inverse Rendering of Geometry"), ``L`` the combinatorial graph Laplacian.

    Adam normalises each coordinate's step, so a vertex that only gets weak, noisy gradients (a triangle smaller
    than a pixel, a 75% pixel sample) still takes full-size steps and the surface crumples. In ``u`` the same
    steps are low-pass filtered before they reach the positions: smooth motions keep their speed (``L`` maps
    constants to zero), zig-zags are damped by ``1 / (1 + lambda * eigenvalue)``. The optimum is unchanged.
    """

    def __init__(self, mesh: DeformMesh, lr: float, smoothing_lambda: float) -> None:
        import scipy.sparse as sp
        from scipy.sparse.linalg import splu

        self.base = torch.tensor(mesh.verts, dtype=torch.float32)
        edges = mesh.topology.edges.numpy()
        n = len(mesh.verts)
        adjacency = sp.coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n))
        adjacency = (adjacency + adjacency.T).tocsr()
        laplacian = sp.diags(np.asarray(adjacency.sum(1)).ravel()) - adjacency
        self.matrix = (sp.identity(n) + smoothing_lambda * laplacian).tocsc()
        self._solve = splu(self.matrix).solve
        self.offsets = torch.zeros_like(self.base, requires_grad=True)  # u, the optimised variable
        self._current: np.ndarray | None = None
        self.optimizer = torch.optim.Adam([self.offsets], lr=lr)

    def positions(self) -> torch.Tensor:
        return self.base + self.displacement()

    def displacement(self) -> torch.Tensor:
        x = _Solve.apply(self.offsets, self._solve)
        self._current = x.detach().double().numpy()  # what step() holds, without solving again
        return x

    def step(self, moving: torch.Tensor | None = None) -> None:
        """One Adam step on ``u``; with ``moving`` ``[V]`` bool, every other vertex's position is held."""
        if moving is None:
            self.optimizer.step()
        else:
            current = self._current if self._current is not None else self._displacement_np()
            held = current[~moving.numpy()]
            self.optimizer.step()
            with torch.no_grad():
                moved = self._displacement_np()
                moved[~moving.numpy()] = held
                self.offsets.copy_(torch.from_numpy(self.matrix @ moved).to(self.offsets.dtype))
        self._current = None
        self.optimizer.zero_grad(set_to_none=True)

    def current_verts(self) -> np.ndarray:
        return self.base.double().numpy() + self._displacement_np()

    def _displacement_np(self) -> np.ndarray:
        """``[V, 3]`` float64 position offsets now (``M^-1 u``)."""
        return self._solve(self.offsets.detach().double().numpy())
