"""The smooth surface a faceted mesh samples: lifts are exact on a cylinder, creases stay sharp."""

from __future__ import annotations

import numpy as np

from pipeline.geometry.normals import corner_normals
from pipeline.geometry.phong import lifted_onto_smooth_surface


def _cylinder(sides: int, radius_m: float, rows: int = 4, height_m: float = 0.3) -> tuple[np.ndarray, np.ndarray]:
    """An open tube of ``sides`` flat facets round (a sleeve's cross-section), wound outward."""
    angles = np.linspace(0.0, 2 * np.pi, sides, endpoint=False)
    ring = np.stack([radius_m * np.cos(angles), np.zeros(sides), radius_m * np.sin(angles)], axis=1)
    verts = np.concatenate([ring + [0.0, y, 0.0] for y in np.linspace(0.0, height_m, rows)])
    faces = []
    for r in range(rows - 1):
        for k in range(sides):
            a, b = r * sides + k, r * sides + (k + 1) % sides
            faces += [(a, b + sides, b), (a, a + sides, b + sides)]
    return verts, np.array(faces)


def _facet_points(verts: np.ndarray, faces: np.ndarray, seed: int = 0, count: int = 2000) -> np.ndarray:
    rng = np.random.default_rng(seed)
    bary = rng.dirichlet(np.ones(3), count)
    chosen = rng.integers(0, len(faces), count)
    return np.einsum("nk,nkd->nd", bary, verts[faces[chosen]])


def test_lift_puts_a_tubes_facets_onto_its_circle() -> None:
    radius = 0.05
    verts, faces = _cylinder(12, radius)  # facets turn 30 deg: a tight sleeve at a draft template's edge
    points = _facet_points(verts, faces)
    before = np.abs(np.hypot(points[:, 0], points[:, 2]) - radius)
    lifted = lifted_onto_smooth_surface(points, verts, faces)
    after = np.abs(np.hypot(lifted[:, 0], lifted[:, 2]) - radius)
    # a facet's middle lies R(1 - cos 15 deg) = 1.7 mm inside the circle, 1.1 mm on average; lifted, 0.35 and
    # 0.12 mm (exact to second order across the facet; the rest is higher order, largest on the diagonals)
    assert before.max() > 1.5e-3
    assert after.max() < 0.25 * before.max()
    assert after.mean() < 0.15 * before.mean()
    np.testing.assert_allclose(lifted[:, 1], points[:, 1], atol=1e-9)  # along the axis nothing moves


def test_the_meshs_own_vertices_stay_put() -> None:
    verts, faces = _cylinder(10, 0.08)
    np.testing.assert_allclose(lifted_onto_smooth_surface(verts, verts, faces), verts, atol=1e-9)


def _folded_sheet(fold_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """Two flat strips meeting at the line x = 0 (a pressed crease), the second turned ``fold_deg`` up."""
    xs = np.array([-0.1, -0.05, 0.0])
    turn = np.radians(fold_deg)
    rows = []
    for z in (0.0, 0.05, 0.1):
        left = [(x, 0.0, z) for x in xs]
        right = [(0.05 * k * np.cos(turn), 0.05 * k * np.sin(turn), z) for k in (1, 2)]
        rows.append(left + right)
    verts = np.array(rows, dtype=np.float64).reshape(-1, 3)
    faces = []
    for r in range(2):
        for c in range(4):
            a, b = r * 5 + c, r * 5 + c + 1
            faces += [(a, b, b + 5), (a, b + 5, a + 5)]
    return verts, np.array(faces)


def test_a_crease_keeps_its_flat_sides() -> None:
    verts, faces = _folded_sheet(90.0)
    normals = corner_normals(verts, faces, crease_deg=60.0)
    # the corners at the fold line keep their own side's normal: one side +-Y, the other +-X
    at_fold = faces == 7  # a vertex on the fold line (x = 0, z = 0.05)
    sides = {tuple(np.round(np.abs(n), 6)) for n in normals[at_fold]}
    assert sides == {(0.0, 1.0, 0.0), (1.0, 0.0, 0.0)}
    points = _facet_points(verts, faces, count=500)
    np.testing.assert_allclose(lifted_onto_smooth_surface(points, verts, faces), points, atol=1e-9)


def test_a_gentle_bend_is_smoothed() -> None:
    verts, faces = _folded_sheet(20.0)
    normals = corner_normals(verts, faces, crease_deg=60.0)
    at_fold = faces == 7
    assert len({tuple(np.round(n, 6)) for n in normals[at_fold]}) == 1  # one shared normal: no crease
    points = _facet_points(verts, faces, count=500)
    moved = np.linalg.norm(lifted_onto_smooth_surface(points, verts, faces) - points, axis=1)
    assert moved.max() > 1e-4  # the facets beside the bend are rounded
