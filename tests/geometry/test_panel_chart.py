"""The panel chart: pattern coordinates recovered at points on (and just off) a sewn mesh's triangles."""

import numpy as np
import pytest

from pipeline.geometry.panel_chart import PanelChart, load_panel_chart


def _two_panels():
    """Two 0.4 x 0.6 m panels meeting at a seam (x = 0), folded 90 degrees about it, each with its own pattern
    coordinates (the second panel's grain turned a quarter turn)."""
    xs, ys = np.linspace(0.0, 0.4, 5), np.linspace(0.0, 0.6, 7)
    grid = np.array([(x, y) for y in ys for x in xs])
    quads = [(j * 5 + i, j * 5 + i + 1, (j + 1) * 5 + i + 1, (j + 1) * 5 + i) for j in range(6) for i in range(4)]
    tris = np.array([t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))])
    front = np.c_[grid[:, 0], grid[:, 1], np.zeros(len(grid))]          # in the z = 0 plane
    side = np.c_[np.zeros(len(grid)), grid[:, 1], -grid[:, 0]]         # in the x = 0 plane
    vertices = np.vstack([front, side])
    faces = np.vstack([tris, tris + len(grid)])
    uv_front = grid[tris]
    uv_side = grid[tris][..., ::-1] + 5.0  # the side panel's grain across its height, and its own origin
    return vertices, faces, np.concatenate([uv_front, uv_side])


def test_points_on_the_triangles_get_their_pattern_coordinates():
    vertices, faces, face_uv = _two_panels()
    chart = PanelChart(vertices, faces, face_uv)
    rng = np.random.default_rng(0)
    face = rng.integers(0, len(faces), 500)
    bary = rng.dirichlet((1, 1, 1), 500)
    points = np.einsum("nc,ncd->nd", bary, vertices[faces[face]])
    expected = np.einsum("nc,ncd->nd", bary, face_uv[face])
    u, v = chart.uv(points + rng.normal(0, 3e-4, points.shape))  # sub-millimetre off the surface
    # on the seam itself a point belongs to both panels: judge the points a few millimetres away from it
    off_seam = np.maximum(np.abs(points[:, 0]), np.abs(points[:, 2])) > 3e-3
    assert off_seam.sum() > 450
    np.testing.assert_allclose(np.c_[u, v][off_seam], expected[off_seam], atol=2e-3)


def test_the_print_follows_each_panel_not_one_wrap():
    vertices, faces, face_uv = _two_panels()
    chart = PanelChart(vertices, faces, face_uv)
    up_front = np.c_[np.full(7, 0.2), np.linspace(0.05, 0.55, 7), np.zeros(7)]
    up_side = np.c_[np.zeros(7), np.linspace(0.05, 0.55, 7), np.full(7, -0.2)]
    u_f, v_f = chart.uv(up_front)
    u_s, v_s = chart.uv(up_side)
    # up the front panel runs along its grain (v); up the side panel, whose grain is turned, runs along u
    assert np.ptp(v_f) == pytest.approx(0.5, abs=1e-6) and np.ptp(u_f) == pytest.approx(0.0, abs=1e-6)
    assert np.ptp(u_s) == pytest.approx(0.5, abs=1e-6) and np.ptp(v_s) == pytest.approx(0.0, abs=1e-6)
    assert chart.snap_period(0.037) == 0.037


def test_a_panels_file_for_another_mesh_is_not_used(tmp_path):
    vertices, faces, face_uv = _two_panels()
    path = tmp_path / "template.panels.npz"
    np.savez(path, face_uv_m=face_uv.astype(np.float32), panel_id=np.zeros(len(vertices), np.int32))
    assert load_panel_chart(path, vertices, faces) is not None
    assert load_panel_chart(path, vertices, faces[:-2]) is None
    assert load_panel_chart(tmp_path / "absent.npz", vertices, faces) is None
