"""IPC time stepping on small scenes: cloth on a static sphere and a sphere pushing into cloth, never crossing."""

import numpy as np
import trimesh

from pipeline.drape.checks import garment_body_crossings, garment_self_crossings
from pipeline.drape.contact import ContactScene
from pipeline.drape.elastic import ClothElasticity, ClothMaterial, build_rest
from pipeline.drape.solver import ClothSolver, SolverConfig
from tests.drape.test_elastic import grid


def cloth_over_sphere(n: int = 10, height_m: float = 0.105):
    vertices, faces = grid(n, size_m=0.3)
    vertices[:, 1] = height_m
    sphere = trimesh.creation.icosphere(2, radius=0.1)
    return vertices, faces, np.asarray(sphere.vertices), np.asarray(sphere.faces)


def make_solver(vertices, faces, body, body_faces):
    elastic = ClothElasticity(build_rest(vertices, faces, 0.2), ClothMaterial())
    scene = ContactScene.build(vertices, faces, body, body_faces, 1e-3)
    return ClothSolver(elastic, scene, vertices, body, SolverConfig()), scene


def test_ccd_caps_a_move_through_the_body():
    vertices, faces, body, body_faces = cloth_over_sphere()
    scene = ContactScene.build(vertices, faces, body, body_faces, 1e-3)
    through = vertices - np.array([0.0, 0.3, 0.0])
    alpha = scene.collision_free_step(vertices, body, through, body)
    assert 0.0 < alpha < 0.05  # the sphere top is 5 mm below, the move is 300 mm
    assert not scene.has_intersections(vertices + alpha * (through - vertices), body)
    assert scene.has_intersections(vertices + 0.5 * (through - vertices), body)


def test_cloth_falls_onto_a_sphere_and_rests_on_it_without_crossing():
    vertices, faces, body, body_faces = cloth_over_sphere()
    solver, scene = make_solver(vertices, faces, body, body_faces)
    centre = np.argmin(np.linalg.norm(vertices[:, [0, 2]], axis=1))
    for _ in range(6):
        solver.step(body, 1 / 24)
        assert garment_body_crossings(solver.x, faces, body, body_faces) == 0
        assert garment_self_crossings(solver.x, faces) == 0
        assert scene.minimum_distance(solver.x, body, 0.01) > 0.0
    # the free corners sag under gravity while the centre is held by the sphere (top at y = 0.1)
    assert solver.x[:, 1].min() < 0.09
    assert 0.095 < solver.x[centre, 1] < 0.102  # on the faceted sphere, not through it


def test_a_moving_body_pushes_the_cloth_ahead_of_it():
    vertices, faces, body, body_faces = cloth_over_sphere(height_m=0.104)
    solver, scene = make_solver(vertices, faces, body, body_faces)
    lift = np.array([0.0, 0.02, 0.0])
    for k in range(1, 4):
        report = solver.step(body + k * lift, 1 / 24)
        assert report.body_reached
        assert not scene.has_intersections(solver.x, solver.body)
        assert garment_body_crossings(solver.x, faces, solver.body, body_faces) == 0
    centre = np.argmin(np.linalg.norm(vertices[:, [0, 2]], axis=1))
    assert solver.x[centre, 1] > 0.095 + 3 * 0.02  # carried up 6 cm with the sphere, resting on its facets


def test_two_stacked_sheets_land_on_each_other_not_through():
    lower, faces = grid(8, size_m=0.3)
    lower[:, 1] = 0.104
    upper = lower + np.array([0.0, 0.004, 0.0])
    vertices = np.concatenate([lower, upper])
    both = np.concatenate([faces, faces + len(lower)])
    sphere = trimesh.creation.icosphere(2, radius=0.1)
    body, body_faces = np.asarray(sphere.vertices), np.asarray(sphere.faces)
    solver, scene = make_solver(vertices, both, body, body_faces)
    for _ in range(5):
        solver.step(body, 1 / 24)
        assert garment_self_crossings(solver.x, both) == 0
        assert garment_body_crossings(solver.x, both, body, body_faces) == 0
    gap = solver.x[len(lower):, 1] - solver.x[: len(lower), 1]
    assert gap.min() > 0.0  # every upper vertex is still above its twin in the lower sheet
    assert solver.x[:, 1].min() < 0.09  # and both sheets did fall around the sphere
