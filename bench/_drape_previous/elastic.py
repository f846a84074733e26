"""Cloth elasticity: a StVK membrane per triangle and a discrete-shell bending term per interior edge (paper §3.5).

Everything is closed-form numpy over all elements at once. The membrane Hessian is exact and projected to positive
semi-definite per triangle (in deformation-gradient space), the bending Hessian is its Gauss-Newton part
k w grad(theta) grad(theta)^T, PSD by construction: together a projected-Newton system that is always solvable.
Rest quantities come from the garment's rest shape scaled by a tightness factor.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from pipeline.drape.fit import interior_hinges  # the one copy; kept where the PBD fit uses it


@dataclass(frozen=True)
class ClothRest:
    """Rest state of a garment mesh: everything the elastic energies need besides the current positions."""

    faces: np.ndarray
    """[T, 3] triangle vertex ids."""
    hinges: np.ndarray
    """[H, 4] interior edges as (edge a, edge b, opposite of face 1, opposite of face 2)."""
    dm_inv: np.ndarray
    """[T, 2, 2] inverse of each triangle's rest edge matrix in its own 2D frame."""
    area_m2: np.ndarray
    """[T] rest triangle areas."""
    hinge_rest_angle: np.ndarray
    """[H] rest dihedral angles (radians)."""
    hinge_weight: np.ndarray
    """[H] discrete-shell weight 3 |e|^2 / (A1 + A2) (dimensionless)."""
    vertex_mass_kg: np.ndarray
    """[N] lumped mass: a third of the adjacent triangles' mass."""


def dihedral_angle(x: np.ndarray) -> np.ndarray:
    """Signed angle between the normals of triangles (a, b, c) and (b, a, d); x is [H, 4, 3]. Zero when flat."""
    a, b, c, d = x[:, 0], x[:, 1], x[:, 2], x[:, 3]
    edge = b - a
    n1 = np.cross(edge, c - a)
    n2 = np.cross(d - a, edge)
    sin_term = (np.cross(n1, n2) * edge).sum(-1) / np.linalg.norm(edge, axis=-1)
    return np.arctan2(sin_term, (n1 * n2).sum(-1))


def dihedral_angle_gradient(x: np.ndarray) -> np.ndarray:
    """d(angle)/d(a, b, c, d) as [H, 4, 3] (Bridson et al. 2003's bending modes, in closed form)."""
    a, b, c, d = x[:, 0], x[:, 1], x[:, 2], x[:, 3]
    edge = b - a
    edge_len = np.linalg.norm(edge, axis=1, keepdims=True)
    edge_dir = edge / edge_len
    n1 = np.cross(edge, c - a)
    n2 = np.cross(d - a, edge)
    q1 = n1 / (n1 * n1).sum(1, keepdims=True)
    q2 = n2 / (n2 * n2).sum(1, keepdims=True)
    grad_c = -edge_len * q1
    grad_d = -edge_len * q2
    grad_a = -(((c - b) * edge_dir).sum(1, keepdims=True) * q1 + ((d - b) * edge_dir).sum(1, keepdims=True) * q2)
    grad_b = ((c - a) * edge_dir).sum(1, keepdims=True) * q1 + ((d - a) * edge_dir).sum(1, keepdims=True) * q2
    return np.stack([grad_a, grad_b, grad_c, grad_d], axis=1)


def build_rest(rest_positions_m: np.ndarray, faces: np.ndarray, density_kg_m2: float, tightness: float = 1.0) -> ClothRest:
    """Rest state from the garment's rest shape; ``tightness`` < 1 shrinks the rest lengths (a tighter fit)."""
    if tightness <= 0:
        raise ValueError("tightness must be positive")
    x = np.asarray(rest_positions_m, dtype=np.float64) * tightness
    faces = np.asarray(faces, dtype=np.int64)
    tri = x[faces]
    e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    len1 = np.linalg.norm(e1, axis=1)
    u = e1 / len1[:, None]
    normal = np.cross(e1, e2)
    area = 0.5 * np.linalg.norm(normal, axis=1)
    if np.any(area <= 1e-14):
        raise ValueError("garment has degenerate (zero-area) triangles")
    w = np.cross(normal / (2 * area[:, None]), u)
    dm = np.zeros((len(faces), 2, 2))
    dm[:, 0, 0], dm[:, 0, 1], dm[:, 1, 1] = len1, (e2 * u).sum(1), (e2 * w).sum(1)
    hinges = interior_hinges(faces)
    hinge_x = x[hinges]
    edge = hinge_x[:, 1] - hinge_x[:, 0]
    a1 = 0.5 * np.linalg.norm(np.cross(edge, hinge_x[:, 2] - hinge_x[:, 0]), axis=1)
    a2 = 0.5 * np.linalg.norm(np.cross(edge, hinge_x[:, 3] - hinge_x[:, 0]), axis=1)
    mass = np.zeros(len(x))
    np.add.at(mass, faces.ravel(), np.repeat(area * density_kg_m2 / 3.0, 3))
    return ClothRest(
        faces=faces,
        hinges=hinges,
        dm_inv=np.linalg.inv(dm),
        area_m2=area,
        hinge_rest_angle=dihedral_angle(hinge_x) if len(hinges) else np.zeros(0),
        hinge_weight=3.0 * (edge * edge).sum(1) / (a1 + a2),
        vertex_mass_kg=mass,
    )


@dataclass(frozen=True)
class ClothMaterial:
    """Membrane (2D Lamé, N/m) and bending (N·m) stiffness: cloth-like, stiff enough to keep the generated shape."""

    stretch_mu_n_m: float = 2000.0
    stretch_lambda_n_m: float = 1000.0
    bend_k_nm: float = 2e-5


@dataclass(frozen=True)
class SparsePattern:
    """A fixed CSR sparsity pattern for summing element blocks; assembly is one ``bincount`` per call."""

    shape: tuple[int, int]
    indptr: np.ndarray
    indices: np.ndarray
    slot_of_entry: np.ndarray
    """[E] CSR data slot that each element-block entry (in flattened block order) adds into."""

    @classmethod
    def of_elements(cls, n: int, element_dofs: list[np.ndarray]) -> "SparsePattern":
        rows = np.concatenate([np.repeat(d, d.shape[1], axis=1).ravel() for d in element_dofs])
        cols = np.concatenate([np.tile(d, (1, d.shape[1])).ravel() for d in element_dofs])
        keys, slot = np.unique(rows.astype(np.int64) * n + cols, return_inverse=True)
        indptr = np.searchsorted(keys // n, np.arange(n + 1))
        return cls((n, n), indptr, (keys % n).astype(np.int32), slot)

    def assemble(self, values: np.ndarray) -> sp.csr_matrix:
        data = np.bincount(self.slot_of_entry, weights=values, minlength=len(self.indices))
        return sp.csr_matrix((data, self.indices, self.indptr), shape=self.shape)


def _project_psd(hess: np.ndarray) -> np.ndarray:
    """Clamp the eigenvalues of each [k, k] block at zero."""
    eigval, eigvec = np.linalg.eigh(0.5 * (hess + np.swapaxes(hess, -1, -2)))
    return (eigvec * np.maximum(eigval, 0.0)[..., None, :]) @ np.swapaxes(eigvec, -1, -2)


class ClothElasticity:
    """Energy, gradient and PSD sparse Hessian of a garment's elasticity at given positions [N, 3]."""

    def __init__(self, rest: ClothRest, material: ClothMaterial) -> None:
        self.rest = rest
        self.material = material
        self.n_vertices = len(rest.vertex_mass_kg)
        d = rest.dm_inv
        # dF[:, j] / dx_v = coef[j, v] * I3 for F = Ds Dm^-1, Ds = [x1 - x0, x2 - x0]
        self._coef = np.stack([-(d[:, 0, :] + d[:, 1, :]), d[:, 0, :], d[:, 1, :]], axis=2)
        self._face_dofs = (3 * rest.faces[:, :, None] + np.arange(3)).reshape(len(rest.faces), 9)
        self._hinge_dofs = (3 * rest.hinges[:, :, None] + np.arange(3)).reshape(len(rest.hinges), 12)
        # x (9 dofs) -> vec(F) (6) as one [T, 6, 9] matrix, so Hessian blocks are two batched matmuls
        self._f_of_x = np.einsum("tjv,ab->tjavb", self._coef, np.eye(3)).reshape(len(rest.faces), 6, 9)
        self._pattern = SparsePattern.of_elements(3 * self.n_vertices, [self._face_dofs, self._hinge_dofs])

    def _deformation(self, x: np.ndarray) -> np.ndarray:
        """[T, 3, 2] deformation gradients."""
        tri = x[self.rest.faces]
        ds = np.stack([tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]], axis=2)
        return ds @ self.rest.dm_inv

    def _green_and_stress(self, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        mu, lam = self.material.stretch_mu_n_m, self.material.stretch_lambda_n_m
        green = 0.5 * (np.swapaxes(f, 1, 2) @ f - np.eye(2))
        trace = green[:, 0, 0] + green[:, 1, 1]
        second_pk = 2 * mu * green + lam * trace[:, None, None] * np.eye(2)
        return green, second_pk

    def energy(self, positions_m: np.ndarray) -> float:
        """Total elastic energy in joules."""
        x = np.asarray(positions_m, dtype=np.float64)
        mu, lam = self.material.stretch_mu_n_m, self.material.stretch_lambda_n_m
        green, _ = self._green_and_stress(self._deformation(x))
        trace = green[:, 0, 0] + green[:, 1, 1]
        membrane = float((self.rest.area_m2 * (mu * (green**2).sum((1, 2)) + 0.5 * lam * trace**2)).sum())
        if not len(self.rest.hinges):
            return membrane
        dtheta = dihedral_angle(x[self.rest.hinges]) - self.rest.hinge_rest_angle
        return membrane + float((0.5 * self.material.bend_k_nm * self.rest.hinge_weight * dtheta**2).sum())

    def gradient(self, positions_m: np.ndarray) -> np.ndarray:
        """dE/dx as a flat [3N] array."""
        x = np.asarray(positions_m, dtype=np.float64)
        f = self._deformation(x)
        _, second_pk = self._green_and_stress(f)
        first_pk = f @ second_pk
        per_vertex = self.rest.area_m2[:, None, None] * np.einsum("tij,tjv->tvi", first_pk, self._coef)
        out = np.zeros(3 * self.n_vertices)
        np.add.at(out, self._face_dofs.ravel(), per_vertex.ravel())
        if len(self.rest.hinges):
            hinge_x = x[self.rest.hinges]
            dtheta = dihedral_angle(hinge_x) - self.rest.hinge_rest_angle
            scale = self.material.bend_k_nm * self.rest.hinge_weight * dtheta
            np.add.at(out, self._hinge_dofs.ravel(), (scale[:, None, None] * dihedral_angle_gradient(hinge_x)).ravel())
        return out

    def membrane_hessian_blocks(self, positions_m: np.ndarray, project: bool = True) -> np.ndarray:
        """[T, 9, 9] exact StVK Hessian per triangle, projected to PSD in F-space unless ``project`` is False."""
        mu, lam = self.material.stretch_mu_n_m, self.material.stretch_lambda_n_m
        f = self._deformation(np.asarray(positions_m, dtype=np.float64))
        _, second_pk = self._green_and_stress(f)
        basis = np.zeros((6, 3, 2))
        for k in range(6):
            basis[k, k % 3, k // 3] = 1.0  # vec(F) stacks F's columns
        d_green = 0.5 * (np.einsum("kai,taj->tkij", basis, f) + np.einsum("tai,kaj->tkij", f, basis))
        d_trace = d_green[:, :, 0, 0] + d_green[:, :, 1, 1]
        d_second = 2 * mu * d_green + lam * d_trace[:, :, None, None] * np.eye(2)
        d_first = np.einsum("kai,tij->tkaj", basis, second_pk) + np.einsum("tai,tkij->tkaj", f, d_second)
        hess_f = np.swapaxes(d_first, 2, 3).reshape(len(f), 6, 6)  # row k: vec(dP) for basis dF_k
        if project:
            hess_f = _project_psd(hess_f)
        blocks = np.swapaxes(self._f_of_x, 1, 2) @ hess_f @ self._f_of_x
        return self.rest.area_m2[:, None, None] * blocks

    def bending_hessian_blocks(self, positions_m: np.ndarray) -> np.ndarray:
        """[H, 12, 12] Gauss-Newton bending Hessian k w g g^T."""
        grad = dihedral_angle_gradient(np.asarray(positions_m, dtype=np.float64)[self.rest.hinges]).reshape(-1, 12)
        scale = self.material.bend_k_nm * self.rest.hinge_weight
        return scale[:, None, None] * grad[:, :, None] * grad[:, None, :]

    def hessian(self, positions_m: np.ndarray) -> sp.csr_matrix:
        """Sum of PSD element Hessians, [3N, 3N] sparse."""
        values = [self.membrane_hessian_blocks(positions_m).ravel()]
        if len(self.rest.hinges):
            values.append(self.bending_hessian_blocks(positions_m).ravel())
        return self._pattern.assemble(np.concatenate(values))

    def max_stretch(self, positions_m: np.ndarray) -> float:
        """Largest principal stretch over all triangles (1.0 = rest length)."""
        return float(np.linalg.svd(self._deformation(np.asarray(positions_m, dtype=np.float64)), compute_uv=False).max())
