"""The drape's contact rules against the body's geometry, without a simulation: a cloth edge lying across a sharp
edge of the (triangle-mesh) body, each vertex at the radius the drape keeps it at, clears that edge; and a body that
moves faster than the engine's contact band gets more substeps.

The case behind both: a job's remeshed trousers ("navy wool trousers", draft, seed 1) failed walk frame 4, a 2.6 cm
hem edge on the proxy body's foot, whose faces turn by 80 degrees there, each vertex at its radius of 6.6 mm (the
12 mm bump rule), at 4, 8 and 16 substeps; with that fixed, its fast walk frames crossed the shins at 4 substeps."""

import numpy as np
import pytest
import trimesh

from pipeline.cloth.contact_check import cloth_crosses, ridge_clearance_m
from pipeline.drape.drape import DrapeConfig, contact_radius_m, motion_substeps


def _wedge(turn_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """A closed prism whose top edge (along z, at the origin) is a convex edge whose two faces turn by ``turn_deg``;
    its other edges are 10 cm and more away."""
    half = np.radians(turn_deg) / 2
    width, length = 0.12, 0.3
    down = width * np.sin(half)
    section = [(0.0, 0.0), (width * np.cos(half), -down), (-width * np.cos(half), -down)]
    points = [(x, y, z) for x, y in section for z in (-length / 2, length / 2)]
    hull = trimesh.convex.convex_hull(np.array(points))
    return np.asarray(hull.vertices), np.asarray(hull.faces)


def _across(turn_deg: float, edge_m: float, radius_m: np.ndarray) -> np.ndarray:
    """A cloth triangle A, B, C: A and B ``edge_m`` apart straddling the wedge's top edge, each at its radius from
    its face; C above the edge, further along it (AC, BC shorter than AB)."""
    half = np.radians(turn_deg) / 2
    r_a, r_b, r_c = radius_m
    # each vertex s along its face from the top edge, then out along the face's normal: A-B = 2 (s cos + r sin)
    s_a = (edge_m / 2 - r_a * np.sin(half)) / np.cos(half)
    s_b = (edge_m / 2 - r_b * np.sin(half)) / np.cos(half)
    a = [s_a * np.cos(half) + r_a * np.sin(half), -s_a * np.sin(half) + r_a * np.cos(half), 0.0]
    b = [-s_b * np.cos(half) - r_b * np.sin(half), -s_b * np.sin(half) + r_b * np.cos(half), 0.0]
    c = [0.0, r_c, 0.6 * edge_m]
    return np.array([a, b, c])


FACES = np.array([[0, 1, 2]])


@pytest.mark.parametrize("turn_deg", [80.0, 100.0])
def test_a_long_cloth_edge_clears_a_sharp_body_edge_at_its_radius(turn_deg):
    body_m, body_faces = _wedge(turn_deg)
    edge_m = 0.026  # the job's hem edge on the foot
    placed = _across(turn_deg, edge_m, np.full(3, 0.003))
    assert np.isclose(np.linalg.norm(placed[0] - placed[1]), edge_m)
    new = contact_radius_m(placed, FACES, DrapeConfig(), (placed, body_m, body_faces))
    old = contact_radius_m(placed, FACES, DrapeConfig(sharp_body_edges=False), (placed, body_m, body_faces))
    # the smooth 12 mm bump's clearance (the rule alone before) lets the body's edge through between A and B
    assert cloth_crosses(_across(turn_deg, edge_m, old), FACES, body_m, body_faces)
    assert new[0] >= ridge_clearance_m(edge_m, np.radians(turn_deg)) - 1e-9 > old[0]
    assert not cloth_crosses(_across(turn_deg, edge_m, new), FACES, body_m, body_faces)
    # the bound is tight: half a millimetre under the edge's height, the body is through again
    assert cloth_crosses(_across(turn_deg, edge_m, new - 1.5e-3), FACES, body_m, body_faces)


def test_a_gentle_body_edge_keeps_the_bump_radius():
    body_m, body_faces = _wedge(20.0)
    placed = _across(20.0, 0.026, np.full(3, 0.003))
    new = contact_radius_m(placed, FACES, DrapeConfig(), (placed, body_m, body_faces))
    assert np.array_equal(new, contact_radius_m(placed, FACES, DrapeConfig()))
    assert not cloth_crosses(_across(20.0, 0.026, new), FACES, body_m, body_faces)


def test_a_sharp_edge_out_of_reach_raises_nothing():
    body_m, body_faces = _wedge(100.0)
    placed = _across(100.0, 0.026, np.full(3, 0.003)) + [0.0, 0.2, 0.0]  # 20 cm above it
    new = contact_radius_m(placed, FACES, DrapeConfig(), (placed, body_m, body_faces))
    assert np.array_equal(new, contact_radius_m(placed, FACES, DrapeConfig()))


def test_the_substeps_keep_the_body_near_the_garment_within_the_contact_band():
    config = DrapeConfig()  # 24 fps, at least 4 substeps; band: 3 mm radius + 5 mm gap
    rest = np.random.default_rng(0).uniform(-0.1, 0.1, (50, 3))
    speed = np.array([0.0, 0.5, 1.0, 2.0])  # m/s: 0, 20.8, 41.7, 83.3 mm a frame
    frames = rest[None] + (np.cumsum(speed) / config.fps)[:, None, None] * np.array([1.0, 0.0, 0.0])
    near = np.ones(len(rest), dtype=bool)
    substeps = motion_substeps(frames, near, config)
    assert substeps.tolist() == [4, 4, 6, 11]
    per_substep_m = np.diff(frames[:, 0, 0]) / substeps[1:]
    assert np.all(per_substep_m <= 0.008 + 1e-12)
    # a fast part of the body away from the garment (a hand, under trousers) does not count
    frames[:, 0] += np.arange(4)[:, None] * [0.0, 0.3, 0.0]
    near[0] = False
    assert motion_substeps(frames, near, config).tolist() == [4, 4, 6, 11]
    assert motion_substeps(frames, near, DrapeConfig(body_step_m=np.inf)).tolist() == [4, 4, 4, 4]


@pytest.fixture(scope="module")
def proxy_body():
    """The drape's contact body at rest: anny's mesh decimated to 6000 triangles, as ``drape_garment`` makes it."""
    from pipeline.body.pose import bone_labels, make_proxy, pose_body
    from pipeline.geometry.normals import outward_faces

    full = pose_body(np.zeros((1, len(bone_labels()), 3)))
    proxy = make_proxy(full.vertices_m[0], full.faces, DrapeConfig().body_faces)
    body_m = proxy.apply(full.vertices_m)[0]
    return body_m, outward_faces(body_m, proxy.faces)


def _straddling(body: trimesh.Trimesh, k: int, edge_m: float, radius_m: np.ndarray) -> np.ndarray:
    """A cloth triangle A, B, C on the body's convex edge ``k`` (of ``face_adjacency``): A and B ``edge_m`` apart
    across its middle, each on one of its faces at its radius; C above the edge, further along it."""
    a, b = body.vertices[body.face_adjacency_edges[k]]
    along, middle, half = (b - a) / np.linalg.norm(b - a), 0.5 * (a + b), body.face_adjacency_angles[k] / 2
    placed = []
    for face, r in zip(body.face_adjacency[k], radius_m[:2]):
        normal = body.face_normals[face]
        away = np.cross(along, normal)
        away *= np.sign(away @ (body.triangles_center[face] - middle))
        placed.append(middle + (edge_m / 2 - r * np.sin(half)) / np.cos(half) * away + r * normal)
    up = body.face_normals[body.face_adjacency[k]].sum(0)
    placed.append(middle + 0.6 * edge_m * along + radius_m[2] * up / np.linalg.norm(up))
    return np.array(placed)


def test_the_hem_on_the_proxy_bodys_heel_clears_it_at_its_radius(proxy_body):
    """The job's failing frame, without the simulation: the proxy's sharpest edge at the back of the left heel (80
    degrees), a 2.6 cm hem edge across it, each vertex exactly at its radius from the body (as the engine holds it)."""
    body_m, body_faces = proxy_body
    body = trimesh.Trimesh(body_m, body_faces, process=False)
    middle = body_m[body.face_adjacency_edges].mean(1)
    heel = body.face_adjacency_convex & (middle[:, 0] < 0) & (middle[:, 1] > 0.05) & (middle[:, 1] < 0.12) & (
        middle[:, 2] < -0.03)
    k = np.flatnonzero(heel)[np.argmax(body.face_adjacency_angles[heel])]
    assert np.degrees(body.face_adjacency_angles[k]) > 60.0
    placed = _straddling(body, k, 0.026, np.full(3, 0.003))
    new = contact_radius_m(placed, FACES, DrapeConfig(), (placed, body_m, body_faces))
    old = contact_radius_m(placed, FACES, DrapeConfig(sharp_body_edges=False), (placed, body_m, body_faces))
    for radius_m, crosses in ((old, True), (new, False), (new - 1.5e-3, True)):
        cloth = _straddling(body, k, 0.026, radius_m)
        assert np.allclose(trimesh.proximity.closest_point(body, cloth)[1], radius_m, atol=2e-4)
        assert cloth_crosses(cloth, FACES, body_m, body_faces) == crosses
