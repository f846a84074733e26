"""IPC contact between the garment, itself and the (moving) body, through ``ipctk`` (paper §3.5, CIPC).

The scene is one collision mesh: garment vertices first (simulated), body vertices after them (a prescribed
boundary). Body-body pairs are filtered out, so the body may touch itself (armpits, thighs) without effect.
"""

from __future__ import annotations

from dataclasses import dataclass

import ipctk
import numpy as np
import scipy.sparse as sp


def _edges_of(faces: np.ndarray) -> np.ndarray:
    edges = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    return np.unique(edges, axis=0)


def _f64(x: np.ndarray) -> np.ndarray:
    return np.asfortranarray(x, dtype=np.float64)


@dataclass
class ContactScene:
    """Garment + body as one ``ipctk.CollisionMesh``; positions are passed as (garment [N, 3], body [M, 3])."""

    n_garment: int
    n_body: int
    mesh: ipctk.CollisionMesh
    dhat_m: float
    barrier: ipctk.BarrierPotential

    @classmethod
    def build(
        cls,
        garment_rest_m: np.ndarray,
        garment_faces: np.ndarray,
        body_rest_m: np.ndarray,
        body_faces: np.ndarray,
        dhat_m: float,
    ) -> "ContactScene":
        n = len(garment_rest_m)
        faces = np.concatenate([np.asarray(garment_faces), np.asarray(body_faces) + n]).astype(np.int32)
        rest = np.concatenate([garment_rest_m, body_rest_m])
        mesh = ipctk.CollisionMesh(_f64(rest), np.asfortranarray(_edges_of(faces), dtype=np.int32), np.asfortranarray(faces))
        mesh.can_collide = ipctk.make_static_obstacle_filter(n)
        return cls(n, len(body_rest_m), mesh, dhat_m, ipctk.BarrierPotential(dhat_m, 1.0))

    def stack(self, garment_m: np.ndarray, body_m: np.ndarray) -> np.ndarray:
        return _f64(np.concatenate([garment_m, body_m]))

    def collisions(self, garment_m: np.ndarray, body_m: np.ndarray) -> ipctk.NormalCollisions:
        """Active contact pairs (closer than dhat)."""
        found = ipctk.NormalCollisions()
        found.build(self.mesh, self.stack(garment_m, body_m), self.dhat_m)
        return found

    def energy(self, found: ipctk.NormalCollisions, garment_m: np.ndarray, body_m: np.ndarray) -> float:
        """Unscaled barrier energy (multiply by the barrier stiffness)."""
        return float(self.barrier(found, self.mesh, self.stack(garment_m, body_m)))

    def gradient(self, found: ipctk.NormalCollisions, garment_m: np.ndarray, body_m: np.ndarray) -> np.ndarray:
        """Unscaled barrier gradient on the garment's dofs, flat [3N]."""
        full = self.barrier.gradient(found, self.mesh, self.stack(garment_m, body_m))
        return np.asarray(full)[: 3 * self.n_garment]

    def hessian_blocks(
        self, found: ipctk.NormalCollisions, garment_m: np.ndarray, body_m: np.ndarray
    ) -> tuple[sp.csr_matrix, sp.csr_matrix]:
        """PSD-projected barrier Hessian: garment-garment block [3N, 3N] and garment-body block [3N, 3M]."""
        full = sp.csr_matrix(
            self.barrier.hessian(
                found, self.mesh, self.stack(garment_m, body_m), project_hessian_to_psd=ipctk.PSDProjectionMethod.CLAMP
            )
        )
        k = 3 * self.n_garment
        return full[:k, :k], full[:k, k:]

    def collision_free_step(self, garment0, body0, garment1, body1) -> float:
        """Largest fraction in [0, 1] of the straight move from state 0 to state 1 that causes no contact."""
        return float(
            ipctk.compute_collision_free_stepsize(self.mesh, self.stack(garment0, body0), self.stack(garment1, body1))
        )

    def has_intersections(self, garment_m: np.ndarray, body_m: np.ndarray) -> bool:
        return bool(ipctk.has_intersections(self.mesh, self.stack(garment_m, body_m)))

    def minimum_distance(self, garment_m: np.ndarray, body_m: np.ndarray, radius_m: float) -> float:
        """Smallest garment-body or garment-garment distance below ``radius_m`` (``radius_m`` if none is closer)."""
        found = ipctk.NormalCollisions()
        found.build(self.mesh, self.stack(garment_m, body_m), radius_m)
        if found.empty():
            return radius_m
        # ipctk reports the squared distance
        return float(np.sqrt(found.compute_minimum_distance(self.mesh, self.stack(garment_m, body_m))))
