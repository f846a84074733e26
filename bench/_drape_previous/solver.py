"""Implicit cloth time steps with IPC contact against a moving body (paper §3.5, after CIPC).

Each step minimises the incremental potential
    E(x) = 1/(2h^2) |x - x_pred|_M^2 + elasticity(x) + kappa * barrier(x, body)
by projected Newton (PSD element Hessians, one sparse solve per iteration). Every trial move, of the garment and of
the body, is first capped by ``ipctk``'s continuous collision detection, so no iterate ever passes through the body
or the garment itself.

The body is a prescribed boundary: while it has not reached its position for the end of the step, each Newton
iteration moves it the rest of the way together with the garment's response to that move (the garment-body block
of the barrier Hessian times the body displacement), as far as the collision-free step allows; once it is there,
iterations are ordinary Newton steps with a backtracking line search on E.
"""

from __future__ import annotations

from dataclasses import dataclass

import ipctk
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from bench._drape_previous.contact import ContactScene
from bench._drape_previous.elastic import ClothElasticity

GRAVITY_M_S2 = np.array([0.0, -9.81, 0.0])


@dataclass(frozen=True)
class SolverConfig:
    """Time stepping and contact numbers (CIPC uses dhat ~1e-3 of the scene and Newton tolerance ~1e-2 h m/s)."""

    dhat_m: float = 1e-3
    """Barrier activation distance: contact forces act closer than this."""
    newton_tol_m: float = 1e-4
    """Converged when the largest Newton move of a garment vertex is below this."""
    max_newton_iters: int = 40
    max_line_search_halvings: int = 12
    ccd_safety: float = 0.9
    """Fraction of the collision-free step actually taken, so the next iterate keeps a gap."""
    contact_weight_ratio: float = 100.0
    """Barrier force at dhat / 2, in vertex weights (sets the barrier stiffness)."""
    damping_s: float = 0.0
    """Rayleigh-like velocity damping per second (0 = none)."""


@dataclass
class StepReport:
    newton_iterations: int
    body_reached: bool
    converged: bool


class ClothSolver:
    """Garment state (positions, velocities) advanced step by step against a prescribed body trajectory."""

    def __init__(
        self,
        elasticity: ClothElasticity,
        scene: ContactScene,
        garment_m: np.ndarray,
        body_m: np.ndarray,
        config: SolverConfig,
    ) -> None:
        self.elastic = elasticity
        self.scene = scene
        self.config = config
        self.x = np.array(garment_m, dtype=np.float64)
        self.v = np.zeros_like(self.x)
        self.body = np.array(body_m, dtype=np.float64)
        mass = elasticity.rest.vertex_mass_kg
        self.mass_dof = np.repeat(mass, 3)
        if scene.has_intersections(self.x, self.body):
            raise ValueError("initial garment intersects the body or itself")
        self.kappa, self.kappa_max = self._initial_stiffness()
        self._prev_min_dist: float | None = None

    def _initial_stiffness(self) -> tuple[float, float]:
        """Barrier stiffness such that, at half of dhat, the barrier holds ``contact_weight_ratio`` vertex weights.

        ipctk's barrier acts on squared distances, so its force scale is tiny (~1e-9 per unit stiffness at 0.5 mm);
        tying the stiffness to the vertex weight keeps the equilibrium gap near dhat / 2 for any mesh density.
        """
        dhat = self.scene.dhat_m
        gap = 0.5 * dhat
        force_per_stiffness = abs(ipctk.barrier_first_derivative(gap * gap, dhat * dhat) * 2.0 * gap)
        weight_n = float(self.mass_dof.mean()) * float(np.linalg.norm(GRAVITY_M_S2))
        kappa = self.config.contact_weight_ratio * weight_n / force_per_stiffness
        self._diag = float(np.linalg.norm(np.ptp(np.concatenate([self.x, self.body]), axis=0)))
        return kappa, 100.0 * kappa

    def _objective(self, x: np.ndarray, body: np.ndarray, x_pred: np.ndarray, h: float) -> float:
        dx = (x - x_pred).ravel()
        inertia = 0.5 / h**2 * float(dx @ (self.mass_dof * dx))
        found = self.scene.collisions(x, body)
        barrier = self.kappa * self.scene.energy(found, x, body) if not found.empty() else 0.0
        return inertia + self.elastic.energy(x) + barrier

    def _newton_direction(self, x, body, body_move, x_pred, h) -> tuple[np.ndarray, np.ndarray]:
        """Garment move [N, 3] for one Newton iteration, and the gradient it was computed from."""
        dx = (x - x_pred).ravel()
        grad = self.mass_dof * dx / h**2 + self.elastic.gradient(x)
        hess = sp.diags(self.mass_dof / h**2) + self.elastic.hessian(x)
        found = self.scene.collisions(x, body)
        rhs = -grad
        if not found.empty():
            grad_b = self.kappa * self.scene.gradient(found, x, body)
            h_gg, h_gb = self.scene.hessian_blocks(found, x, body)
            grad = grad + grad_b
            hess = hess + self.kappa * h_gg
            rhs = -grad - self.kappa * (h_gb @ body_move.ravel())
        return self._solve(hess.tocsr(), rhs).reshape(-1, 3), grad

    def _solve(self, hess: sp.csr_matrix, rhs: np.ndarray) -> np.ndarray:
        """Direct sparse solve: barrier terms make the system too stiff for unpreconditioned iterative solvers."""
        return spla.spsolve(hess.tocsc(), rhs)

    def step(self, body_target_m: np.ndarray, h: float) -> StepReport:
        """Advance by ``h`` seconds while the body moves to ``body_target_m`` [M, 3]."""
        cfg = self.config
        x0 = self.x.copy()
        x_pred = x0 + h * self.v + h * h * GRAVITY_M_S2
        x, body = self.x.copy(), self.body.copy()
        body_target = np.asarray(body_target_m, dtype=np.float64)
        converged = False
        iterations = 0
        for iterations in range(1, cfg.max_newton_iters + 1):
            body_move = body_target - body
            moving = bool(np.abs(body_move).max() > 0.0)
            direction, grad = self._newton_direction(x, body, body_move, x_pred, h)
            if not moving and np.abs(direction).max() < cfg.newton_tol_m:
                converged = True
                break
            alpha = self.scene.collision_free_step(x, body, x + direction, body + body_move)
            if alpha < 1.0:
                alpha *= cfg.ccd_safety
            if moving:
                # the body's path is prescribed: go as far along it as contact allows, no energy test
                x = x + alpha * direction
                body = body_target.copy() if alpha >= 1.0 else body + alpha * body_move
            else:
                x = self._line_search(x, body, direction, grad, alpha, x_pred, h)
            self._update_stiffness(x, body)
        self.v = (x - x0) / h * (1.0 - cfg.damping_s * h)
        self.x, self.body = x, body
        return StepReport(iterations, bool(np.array_equal(body, body_target)), converged)

    def _line_search(self, x, body, direction, grad, alpha, x_pred, h) -> np.ndarray:
        e0 = self._objective(x, body, x_pred, h)
        slope = float(grad @ direction.ravel())
        for _ in range(self.config.max_line_search_halvings):
            trial = x + alpha * direction
            if self._objective(trial, body, x_pred, h) <= e0 + 1e-4 * alpha * min(slope, 0.0):
                return trial
            alpha *= 0.5
        return x

    def _update_stiffness(self, x: np.ndarray, body: np.ndarray) -> None:
        found = self.scene.collisions(x, body)
        if found.empty():
            return
        # ipctk's stiffness update takes the squared distances its collision set reports
        min_dist = float(found.compute_minimum_distance(self.scene.mesh, self.scene.stack(x, body)))
        if self._prev_min_dist is not None:
            self.kappa = float(
                ipctk.update_barrier_stiffness(self._prev_min_dist, min_dist, self.kappa_max, self.kappa, self._diag)
            )
        self._prev_min_dist = min_dist
