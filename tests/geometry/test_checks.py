import numpy as np
import pytest

from pipeline.geometry import (
    boundary_loops,
    corner_angles_deg,
    degenerate_face_count,
    edge_length_cv,
    is_connected_manifold_with_boundary,
    manifold_report,
    min_angle_deg,
    self_intersecting_pairs,
    self_intersection_count,
)


def open_cylinder(rings=6, segments=16, radius=0.1, height=0.3):
    """A tube with both ends open: 2 boundary loops of ``segments`` vertices each."""
    theta = 2 * np.pi * np.arange(segments) / segments
    verts = [
        [radius * np.cos(t), height * r / (rings - 1), radius * np.sin(t)] for r in range(rings) for t in theta
    ]
    faces = []
    for r in range(rings - 1):
        for s in range(segments):
            a, b = r * segments + s, r * segments + (s + 1) % segments
            c, d = a + segments, b + segments
            faces += [[a, c, b], [b, c, d]]
    return np.array(verts, float), np.array(faces)


def grid(n=5, spacing=1.0):
    xs, ys = np.meshgrid(np.arange(n) * spacing, np.arange(n) * spacing, indexing="ij")
    verts = np.stack([xs.ravel(), ys.ravel(), np.zeros(n * n)], 1)
    faces = []
    for i in range(n - 1):
        for j in range(n - 1):
            a, b, c, d = i * n + j, (i + 1) * n + j, i * n + j + 1, (i + 1) * n + j + 1
            faces += [[a, b, d], [a, d, c]]
    return verts, np.array(faces)


def test_tube_has_two_ordered_boundary_loops_and_is_a_manifold_with_boundary():
    v, f = open_cylinder()
    loops = boundary_loops(f)
    assert sorted(len(l) for l in loops) == [16, 16]
    boundary = {tuple(sorted(e)) for e in np.sort(np.stack([f, np.roll(f, -1, 1)], -1).reshape(-1, 2), 1).tolist()}
    for loop in loops:
        # consecutive loop vertices are joined by mesh edges, and each loop stays on one ring (one height)
        for a, b in zip(loop, np.roll(loop, -1)):
            assert tuple(sorted((int(a), int(b)))) in boundary
        assert np.ptp(v[loop, 1]) == 0
    assert is_connected_manifold_with_boundary(v, f)


def test_closed_surface_and_two_pieces_are_refused():
    v, f = open_cylinder()
    # cap both ends with fans: closed, so no boundary
    top = np.array([[0, 0.3, 0]]); bottom = np.array([[0, 0.0, 0]])
    vc = np.vstack([v, bottom, top]); nb, nt = len(v), len(v) + 1
    caps = [[nb, (s + 1) % 16, s] for s in range(16)] + [[nt, 80 + s, 80 + (s + 1) % 16] for s in range(16)]
    fc = np.vstack([f, caps])
    assert boundary_loops(fc) == []
    assert manifold_report(vc, fc)["boundary_edges"] == 0
    assert not is_connected_manifold_with_boundary(vc, fc)
    v2 = np.vstack([v, v + [1.0, 0, 0]])
    f2 = np.vstack([f, f + len(v)])
    assert manifold_report(v2, f2)["components"] == 2
    assert not is_connected_manifold_with_boundary(v2, f2)


def test_non_manifold_edge_bow_tie_and_flipped_face_are_refused():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1]], float)
    fins = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4]])
    assert manifold_report(v, fins)["non_manifold_edges"] == 1
    assert not is_connected_manifold_with_boundary(v, fins)
    bow = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]], float)
    bow_faces = np.array([[0, 1, 2], [0, 3, 4]])
    assert not manifold_report(bow, bow_faces)["single_fan_vertices"]
    gv, gf = grid(3)
    flipped = gf.copy()
    flipped[0] = flipped[0][::-1]
    assert manifold_report(gv, flipped)["misoriented_edges"] > 0
    assert not is_connected_manifold_with_boundary(gv, flipped)
    assert is_connected_manifold_with_boundary(gv, gf)


def test_angles_edge_spread_and_degenerate_faces():
    eq = np.array([[0, 0, 0], [1, 0, 0], [0.5, np.sqrt(3) / 2, 0]])
    np.testing.assert_allclose(corner_angles_deg(eq, np.array([[0, 1, 2]])), 60.0, atol=1e-9)
    v, f = grid(4)
    assert min_angle_deg(v, f) == pytest.approx(45.0)
    # unit grid of 3x3 cells: 24 unit edges and 9 diagonals of sqrt(2)
    lengths = np.array([1.0] * 24 + [np.sqrt(2)] * 9)
    assert edge_length_cv(v, f) == pytest.approx(lengths.std() / lengths.mean())
    bad = np.array([[0, 1, 2], [0, 0, 1], [0, 1, 3]])
    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [2, 0, 0]], float)  # face 2 is collinear
    assert degenerate_face_count(pts, bad) == 2


def test_self_intersections_found_only_for_crossing_non_adjacent_faces():
    v, f = grid(6, 0.1)
    assert self_intersection_count(v, f) == 0
    # a second sheet pierced through the first, tilted so it crosses many faces
    v2, f2 = grid(4, 0.1)
    v2 = np.stack([np.full(len(v2), 0.23), v2[:, 0] + 0.05, v2[:, 1] - 0.15], axis=1)  # the plane x = 0.23
    verts = np.vstack([v, v2])
    faces = np.vstack([f, f2 + len(v)])
    pairs = self_intersecting_pairs(verts, faces)
    assert len(pairs) > 0
    assert np.all(pairs[:, 0] < len(f)) and np.all(pairs[:, 1] >= len(f))
    # folding the grid flat onto itself without crossing stays clean
    v3 = v.copy()
    v3[:, 2] = 0.02 * np.sin(v3[:, 0] * 30)
    assert self_intersection_count(v3, f) == 0
