"""Every category's draft template: openings, topology, triangle quality, clearance and fit, seeds."""

import numpy as np
import pytest
import gpytoolbox

from pipeline.geometry import (
    boundary_loops,
    degenerate_face_count,
    edge_length_cv,
    is_connected_manifold_with_boundary,
    min_angle_deg,
    self_intersection_count,
)
from pipeline.geometry.clearance import vertex_clearance_m
from pipeline.template.checks import fit_zone_mask
from pipeline.template.params import OPENINGS

from template_cases import CASES, make_spec

MAIN_CASES = [c for c in CASES if c not in ("t-shirt tight", "t-shirt loose", "dress mini")]


@pytest.mark.parametrize("case", MAIN_CASES)
def test_openings_are_exactly_the_categorys_boundary_loops(template_of, case):
    t = template_of(case)
    category = CASES[case][0]
    assert sorted(o.label for o in t.openings) == sorted(OPENINGS[category])
    loops = boundary_loops(t.faces)
    assert sorted(map(tuple, (np.sort(l) for l in loops))) == sorted(tuple(np.sort(o.loop)) for o in t.openings)
    by_label = {o.label: o for o in t.openings}
    for side, sign in (("l", 1), ("r", -1)):
        for kind in ("arm", "leg"):
            if f"{kind}_{side}" in by_label:
                assert sign * by_label[f"{kind}_{side}"].center_m[0] > 0.03  # the garment's left is +X
    if "neck" in by_label:
        assert by_label["neck"].center_m[1] == max(o.center_m[1] for o in t.openings)
    for o in t.openings:
        ring = t.vertices[o.loop]
        assert o.perimeter_m == pytest.approx(np.linalg.norm(ring - np.roll(ring, -1, 0), axis=1).sum())
        assert 0.15 < o.perimeter_m < 5.0


@pytest.mark.parametrize("case", MAIN_CASES)
def test_one_manifold_piece_that_is_simulation_ready(template_of, case):
    t = template_of(case)
    assert is_connected_manifold_with_boundary(t.vertices, t.faces)
    assert min_angle_deg(t.vertices, t.faces) >= 20.0
    assert edge_length_cv(t.vertices, t.faces) <= 0.35
    assert degenerate_face_count(t.vertices, t.faces) == 0
    assert self_intersection_count(t.vertices, t.faces) == 0
    assert len(t.vertices) <= 3000  # the draft budget
    assert len(t.vertices) > 1500  # and it uses it


@pytest.mark.parametrize("case", MAIN_CASES)
def test_outside_the_body_and_resting_on_it(template_of, body, case):
    t = template_of(case)
    clearance = vertex_clearance_m(body, t.vertices)
    assert clearance.min() >= 0.003
    zone = fit_zone_mask(body, t.vertices, t.params.category)
    assert zone.sum() > 20
    # at the fitted zone (shoulders / waistband) the garment sits within its ease plus a little, not floating
    assert np.median(clearance[zone]) < t.params.ease_m + 0.012


@pytest.mark.parametrize("case", MAIN_CASES)
def test_same_seed_same_mesh_other_seed_visibly_different(template_of, body, case):
    from pipeline.template.build import build_template
    from pipeline.presets import get_preset

    first = template_of(case, 0)
    category, fields = CASES[case]
    again = build_template(make_spec(category, **fields), 0, get_preset("draft").template, body)
    np.testing.assert_array_equal(first.vertices, again.vertices)
    np.testing.assert_array_equal(first.faces, again.faces)
    other = template_of(case, 1)
    squared, _, _ = gpytoolbox.squared_distance(first.vertices, other.vertices, other.faces, use_cpp=True)
    surface_moved_m = float(np.percentile(np.sqrt(squared), 95))
    centers = {o.label: o.center_m for o in first.openings}
    opening_moved_m = max(float(np.linalg.norm(o.center_m - centers[o.label])) for o in other.openings)
    perimeters = {o.label: o.perimeter_m for o in first.openings}
    perimeter_change_m = max(abs(o.perimeter_m - perimeters[o.label]) for o in other.openings)
    # visibly different: the surface itself moved, or an opening moved or resized by centimetres
    assert surface_moved_m > 0.005 or opening_moved_m > 0.02 or perimeter_change_m > 0.03


def test_fit_orders_the_ease(template_of, body):
    medians = []
    for case in ("t-shirt tight", "t-shirt", "t-shirt loose"):
        t = template_of(case)
        zone = fit_zone_mask(body, t.vertices, "t-shirt")
        medians.append(float(np.median(vertex_clearance_m(body, t.vertices)[zone])))
    assert medians[0] < medians[1] < medians[2]
    assert template_of("t-shirt tight").params.ease_m < 0.012


def test_lengths_and_sleeves_follow_the_spec(template_of, body):
    def opening(case, label):
        return next(o for o in template_of(case).openings if o.label == label)

    assert opening("dress mini", "hem").center_m[1] > opening("dress sleeveless", "hem").center_m[1] + 0.15
    assert opening("dress sleeved", "hem").center_m[1] < 0.12  # floor length
    wrist = body.landmarks["wrist_l"]
    short = np.linalg.norm(opening("t-shirt", "arm_l").center_m - wrist)
    long = np.linalg.norm(opening("long-sleeve shirt", "arm_l").center_m - wrist)
    assert long < 0.05 < short - 0.15
    # sleeveless armholes sit at the shoulder, far from the wrist
    assert np.linalg.norm(opening("tank top", "arm_l").center_m - wrist) > 0.35
    knee_y, ankle_y = body.measurements.heights_m["knee"], body.measurements.heights_m["ankle"]
    assert opening("trousers", "leg_l").center_m[1] < ankle_y + 0.08
    assert opening("shorts", "leg_l").center_m[1] > knee_y + 0.1
