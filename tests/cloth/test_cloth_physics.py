"""The cloth engine's physics: a sheet rests on a sphere, stitched panels become a tube, fabrics drape in order.

Each test runs newton's Style3D solver on the CPU (the first one in a fresh cache compiles its kernels, ~1-2 min).
"""

import numpy as np
import pytest
import trimesh

from pipeline.cloth.contact_check import cloth_crosses
from pipeline.cloth.cusick import drape_coefficient
from pipeline.cloth.fabrics import FABRICS, fabric_for
from pipeline.cloth.piece import piece_from_surface
from pipeline.cloth.sew import Panel, SewConfig, Stitch, sew
from pipeline.cloth.simulate import ClothSim, Schedule
from pipeline.errors import InvalidInput
from pipeline.geometry.topology import boundary_loops, connected_component_labels
from tests.cloth.panels import rectangle, side_columns

SPHERE_CENTRE = np.array([0.0, 0.5, 0.0])
SPHERE_RADIUS_M = 0.2


def test_a_sheet_dropped_on_a_sphere_comes_to_rest_draped_over_it():
    uv, faces = rectangle(0.6, 0.6, 25, 25)
    sheet = np.stack([uv[:, 0] - 0.3, np.full(len(uv), 0.75), 0.3 - uv[:, 1]], 1)  # XZ plane, facing up
    sphere = trimesh.creation.icosphere(4, radius=SPHERE_RADIUS_M)
    sphere.apply_translation(SPHERE_CENTRE)
    sim = ClothSim(piece_from_surface(sheet, faces), FABRICS["cotton"], sphere.vertices, sphere.faces,
                   Schedule(fps=60, substeps=4))
    lowest = []
    for frame in range(150):
        sim.advance()
        lowest.append(sim.positions()[:, 1].min())
    x = sim.positions()
    gap_m = np.linalg.norm(x - SPHERE_CENTRE, axis=1).min() - SPHERE_RADIUS_M
    assert 0.0 < gap_m < 0.008  # resting on the sphere, at about the contact radius (3 mm), not inside it
    assert x[:, 1].min() < SPHERE_CENTRE[1]  # its corners fell past the equator: it drapes, it is no plate
    assert abs(lowest[-1] - lowest[-30]) < 0.01  # the last half second it barely moved: at rest
    assert np.linalg.norm(sim.velocities(), axis=1).max() < 0.2
    assert not cloth_crosses(x, faces, np.asarray(sphere.vertices), np.asarray(sphere.faces))
    assert np.isfinite(x).all()


def test_two_stitched_rectangles_become_a_tube():
    width, height, nu, nv = 0.3, 0.4, 12, 15
    uv, faces = rectangle(width, height, nu, nv)
    front = np.stack([uv[:, 0] - width / 2, uv[:, 1] + 1.0, np.full(len(uv), 0.08)], 1)
    back = np.stack([width / 2 - uv[:, 0], uv[:, 1] + 1.0, np.full(len(uv), -0.08)], 1)  # seen from behind
    left, right = side_columns(nu, nv)
    panels = [Panel("front", uv, faces, front), Panel("back", uv, faces, back)]
    # the front's left edge meets the back's right edge (both at -X), and the other pair at +X
    stitches = [Stitch(0, left, 1, right), Stitch(0, right, 1, left)]
    garment = sew(panels, stitches, FABRICS["cotton"], config=SewConfig(settle_frames=2))
    assert garment.max_stitch_gap_m <= 1e-3
    assert len(garment.vertices_m) == 2 * nu * nv - 2 * nv  # every stitched pair is one vertex now
    assert len(np.unique(connected_component_labels(garment.faces, len(garment.vertices_m)))) == 1
    loops = boundary_loops(garment.faces)
    assert len(loops) == 2  # top and bottom openings: a tube
    for loop in loops:
        ring = garment.vertices_m[loop]
        perimeter = np.linalg.norm(ring - np.roll(ring, 1, axis=0), axis=1).sum()
        assert perimeter == pytest.approx(2 * width, rel=0.05)
        assert np.ptp(ring[:, 2]) > 0.05  # open, not collapsed flat
    assert set(np.unique(garment.panel_id)) == {0, 1}
    # pattern coordinates kept per face corner: each face's UV triangle has its rest area
    e1, e2 = garment.face_uv_m[:, 1] - garment.face_uv_m[:, 0], garment.face_uv_m[:, 2] - garment.face_uv_m[:, 0]
    uv_area = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]).sum()
    assert uv_area == pytest.approx(2 * width * height, rel=1e-6)


@pytest.fixture(scope="module")
def cusick():
    return {name: drape_coefficient(FABRICS[name]) for name in ("silk", "cotton", "denim", "leather")}


def test_each_fabric_drapes_inside_its_published_cusick_band(cusick):
    for name, result in cusick.items():
        low, high = FABRICS[name].cusick_range_pct
        assert low <= result.drape_coefficient_pct <= high, (name, result)
        assert 3 <= result.nodes <= 9, (name, result)  # real drapemeters see 4-8 folds
        assert result.final_speed_m_s < 0.05, (name, result)


def test_silk_drapes_more_than_cotton_more_than_denim_more_than_leather(cusick):
    dc = [cusick[name].drape_coefficient_pct for name in ("silk", "cotton", "denim", "leather")]
    assert dc == sorted(dc) and len(set(dc)) == 4, dc
    assert cusick["silk"].lowest_m > cusick["denim"].lowest_m  # silk hangs lower than denim


def test_the_crossing_check_sees_a_triangle_through_a_sheet_and_not_one_beside_it():
    uv, faces = rectangle(0.2, 0.2, 5, 5)
    sheet = np.stack([uv[:, 0], np.zeros(len(uv)), uv[:, 1]], 1)
    spike = np.array([[0.1, -0.05, 0.1], [0.12, 0.05, 0.1], [0.1, 0.05, 0.12]])
    assert cloth_crosses(sheet, faces, spike, np.array([[0, 1, 2]]))
    assert not cloth_crosses(sheet, faces, spike + [0.0, 0.06, 0.0], np.array([[0, 1, 2]]))


def test_an_unknown_material_is_refused_naming_the_field():
    with pytest.raises(InvalidInput) as err:
        fabric_for("kevlar")
    assert err.value.field == "material" and "cotton" in err.value.message
    assert fabric_for(None).name == "cotton"
