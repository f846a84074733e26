"""Cloth elasticity: gradients and Hessians against finite differences, rest state, hinges, PSD projection."""

import numpy as np
import pytest

from pipeline.drape.elastic import (
    ClothElasticity,
    ClothMaterial,
    SparsePattern,
    build_rest,
    dihedral_angle,
    dihedral_angle_gradient,
    interior_hinges,
)


def grid(n: int, size_m: float = 0.2) -> tuple[np.ndarray, np.ndarray]:
    xs = np.linspace(-size_m / 2, size_m / 2, n)
    x, z = np.meshgrid(xs, xs)
    vertices = np.stack([x.ravel(), 0.02 * np.sin(20 * x.ravel()), z.ravel()], 1)
    faces = []
    for i in range(n - 1):
        for j in range(n - 1):
            a = i * n + j
            faces += [[a, a + n, a + 1], [a + 1, a + n, a + n + 1]]
    return vertices, np.asarray(faces)


def central_difference(fn, x: np.ndarray, eps: float = 1e-6) -> np.ndarray:
    flat = x.ravel()
    out = []
    for i in range(flat.size):
        step = np.zeros_like(flat)
        step[i] = eps
        out.append((fn((flat + step).reshape(x.shape)) - fn((flat - step).reshape(x.shape))) / (2 * eps))
    return np.asarray(out)


def test_hinges_are_the_interior_edges_of_a_grid():
    vertices, faces = grid(5)
    hinges = interior_hinges(faces)
    # a 4x4-cell grid has 3*4*2 axis-aligned interior edges plus 16 diagonals
    assert len(hinges) == 40
    for a, b, c, d in hinges:
        shared = [f for f in faces if a in f and b in f]
        assert len(shared) == 2 and {c, d} == {int(v) for f in shared for v in f} - {a, b}


def test_energy_and_gradient_vanish_at_rest_and_tightness_stretches():
    vertices, faces = grid(5)
    elastic = ClothElasticity(build_rest(vertices, faces, 0.2), ClothMaterial())
    assert elastic.energy(vertices) == pytest.approx(0.0, abs=1e-18)
    assert np.abs(elastic.gradient(vertices)).max() < 1e-12
    tight = ClothElasticity(build_rest(vertices, faces, 0.2, tightness=0.9), ClothMaterial())
    assert tight.energy(vertices) > 1e-4
    assert tight.max_stretch(vertices) == pytest.approx(1 / 0.9, rel=1e-6)


def test_gradient_matches_finite_differences():
    vertices, faces = grid(5)
    elastic = ClothElasticity(build_rest(vertices, faces, 0.2), ClothMaterial(bend_k_nm=1e-2))
    x = vertices + np.random.default_rng(0).normal(size=vertices.shape) * 5e-3
    numeric = central_difference(elastic.energy, x)
    assert np.abs(numeric - elastic.gradient(x)).max() < 1e-6 * np.abs(numeric).max()


def test_dihedral_gradient_matches_finite_differences():
    x = np.random.default_rng(1).normal(size=(1, 4, 3))
    numeric = central_difference(lambda y: dihedral_angle(y)[0], x).reshape(4, 3)
    assert np.allclose(dihedral_angle_gradient(x)[0], numeric, atol=1e-7)


def test_unprojected_membrane_hessian_matches_finite_differences_and_projection_is_psd():
    vertices, faces = grid(4)
    elastic = ClothElasticity(build_rest(vertices, faces, 0.2), ClothMaterial(bend_k_nm=0.0))
    x = vertices + np.random.default_rng(2).normal(size=vertices.shape) * 1e-2
    exact = SparsePattern.of_elements(x.size, [elastic._face_dofs]).assemble(
        elastic.membrane_hessian_blocks(x, project=False).ravel()
    ).toarray()
    numeric = central_difference(elastic.gradient, x)
    assert np.abs(numeric - exact).max() < 1e-6 * np.abs(exact).max()
    projected = ClothElasticity(build_rest(vertices, faces, 0.2), ClothMaterial(bend_k_nm=1e-2)).hessian(x).toarray()
    assert np.allclose(projected, projected.T)
    assert np.linalg.eigvalsh(projected).min() > -1e-9 * np.abs(projected).max()


def test_mass_is_density_times_area():
    vertices, faces = grid(5, size_m=0.2)
    rest = build_rest(vertices, faces, 0.3)
    assert rest.vertex_mass_kg.sum() == pytest.approx(0.3 * rest.area_m2.sum())
    with pytest.raises(ValueError):
        build_rest(vertices, faces, 0.3, tightness=0.0)
