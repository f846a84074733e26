"""Thin triangles left by a settle are smoothed out in place: same connectivity, small moves, boundary kept on
its own line."""

import numpy as np

from pipeline.pattern.relax import face_min_angles_deg, relax_thin_triangles


def _grid(n: int = 20, spacing_m: float = 0.02):
    u, v = np.meshgrid(np.arange(n) * spacing_m, np.arange(n) * spacing_m)
    verts = np.stack([u.ravel(), v.ravel(), np.zeros(n * n)], 1)
    faces = []
    for j in range(n - 1):
        for i in range(n - 1):
            a = j * n + i
            faces += [[a, a + 1, a + n], [a + 1, a + n + 1, a + n]]
    return verts, np.asarray(faces)


def test_thin_triangles_are_relaxed_above_the_bound_with_small_moves():
    verts, faces = _grid()
    rng = np.random.default_rng(3)
    noisy = verts + np.concatenate([rng.normal(0, 0.004, (len(verts), 2)), np.zeros((len(verts), 1))], 1)
    assert face_min_angles_deg(noisy, faces).min() < 10.0
    relaxed = relax_thin_triangles(noisy, faces, 20.0)
    assert face_min_angles_deg(relaxed, faces).min() >= 20.0
    assert np.abs(relaxed - noisy).max() < 0.02 and np.allclose(relaxed[:, 2], 0.0)


def test_a_mesh_already_within_the_bound_is_left_alone():
    verts, faces = _grid()
    assert np.array_equal(relax_thin_triangles(verts, faces, 20.0), verts)
