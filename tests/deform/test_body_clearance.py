"""The deformer's meshes are lifted off the body: a garment pulled into the body (as a job's trousers were at the
crotch) comes out clear of it by ipctk's test on the full body, moved no more than it had sunk, and still within
the angle bound."""

import numpy as np
import pytest

from pipeline.body import load_body
from pipeline.cloth.contact_check import cloth_crosses
from pipeline.deform.body_clearance import clear_of_body
from pipeline.deform.frame import UnitFrame
from pipeline.deform.mesh_state import DeformMesh
from pipeline.deform.stage import cleared_of_body
from pipeline.geometry import self_intersection_count
from pipeline.geometry.quality import min_angle_deg
from tests.sewn_garments import sewn_garment

SUNK_M = 0.015


@pytest.fixture(scope="module")
def sunk_trousers():
    """Sewn trousers with the legs pulled 1.5 cm towards their own axes (each 2 cm slice towards its own centre: the
    legs slant, and one axis per leg would fold the ankles through themselves): they cross the thighs."""
    body = load_body()
    t = sewn_garment("black leather trousers", seed=3)
    vertices = t.vertices.copy()
    legs = vertices[:, 1] < body.measurements.heights_m["crotch"] - 0.03
    for side in (vertices[:, 0] > 0, vertices[:, 0] <= 0):
        part = np.flatnonzero(legs & side)
        slices = np.floor(vertices[part, 1] / 0.02).astype(int)
        axis = np.zeros((len(part), 2))
        for k in np.unique(slices):
            axis[slices == k] = vertices[part[slices == k]][:, [0, 2]].mean(axis=0)
        offset = vertices[part][:, [0, 2]] - axis
        length = np.linalg.norm(offset, axis=1, keepdims=True)
        vertices[part[:, None], [0, 2]] = axis + offset * np.maximum(length - SUNK_M, 0) / length
    assert cloth_crosses(vertices, t.faces, body.vertices, body.faces)
    assert self_intersection_count(vertices, t.faces) == 0, "sunk, not tangled"
    openings = {o.label: np.asarray(o.loop) for o in t.openings}
    return body, vertices, t.faces, t.vertices, openings


def test_a_sunk_garment_comes_out_clear_of_the_body(sunk_trousers):
    body, vertices, faces, as_made, _ = sunk_trousers
    cleared, report = clear_of_body(body, vertices, faces)
    assert not cloth_crosses(cleared, faces, body.vertices, body.faces)
    assert report["crossed_body"] and not report["crosses_body"] and report["vertices_moved"] > 0
    assert report["max_move_mm"] < 1000 * (SUNK_M + 0.01)  # out to the clearance, not pushed away


def test_the_stage_keeps_the_angle_bound_after_the_lift(sunk_trousers):
    body, vertices, faces, _, openings = sunk_trousers
    frame = UnitFrame.fit(vertices)
    mesh = DeformMesh(frame.to_unit(vertices), faces, openings)
    cleared, report = cleared_of_body(body, mesh, frame, 15.0)
    world = frame.to_world(cleared.verts)
    assert not report["crosses_body"] and not cloth_crosses(world, cleared.faces, body.vertices, body.faces)
    assert min_angle_deg(world, cleared.faces) >= 15.0
