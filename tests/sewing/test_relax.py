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


def test_a_thin_triangles_short_edge_is_stretched_open_with_the_boundary_kept():
    """Two neighbours squeezed together along one row (the short edge of two thin triangles, as in hoodie seed 3's
    hood at the neck): moving them apart along that edge brings both triangles above the bound; the boundary
    stays where it was."""
    from pipeline.pattern.relax import stretch_short_edges

    verts, faces = _grid(8)
    b, c = 3 * 8 + 3, 3 * 8 + 4  # an interior edge along a row
    squeezed = verts.copy()
    squeezed[b, 0] += 0.008
    squeezed[c, 0] -= 0.008
    assert face_min_angles_deg(squeezed, faces).min() < 15.0
    boundary = np.zeros(len(verts), dtype=bool)
    boundary[[k for k in range(len(verts)) if k % 8 in (0, 7) or k // 8 in (0, 7)]] = True
    stretched = stretch_short_edges(squeezed, faces, 20.0, boundary)
    assert face_min_angles_deg(stretched, faces).min() >= 20.0
    assert np.array_equal(stretched[boundary], squeezed[boundary]) and np.allclose(stretched[:, 2], 0.0)
    assert np.abs(stretched - squeezed).max() < 0.01
