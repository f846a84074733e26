"""Waist darts cut into a panel's straight edge (pipeline.pattern.library.darts) and a dress bodice darted to the
waist it is sewn to, checked on the cut (the sewn dresses are checked in test_tops)."""

import numpy as np
import pytest

from pipeline.parse.parser import parse_prompt
from pipeline.pattern.cut import cut_pattern
from pipeline.pattern.design import design_from_spec
from pipeline.pattern.library.common import edge, panel, stitch
from pipeline.pattern.library.darts import (
    WAIST_EASE_M, Dart, darted_edge_labels, darted_pattern, with_darts,
)
from pipeline.pattern.model import Pattern, Placement


def _box(name: str = "box", top_v_m: float = 0.4):
    """A 0.4 m wide panel, hem (edge 0) at V = 0 running -U to +U."""
    return panel(name, [(-0.2, 0.0), (0.2, 0.0), (0.2, top_v_m), (-0.2, top_v_m)], ["hem", "side_p", "top", "side_m"],
                 Placement("torso", {}))


def _lengths(p, labels):
    return [p.edge_length_m([e.label for e in p.edges].index(label)) for label in labels]


def test_a_dart_takes_its_width_out_of_the_edge_and_its_legs_close_on_each_other():
    darted, closing = with_darts(_box(), "hem", [Dart(-0.08, 0.03, 0.15), Dart(0.08, 0.03, 0.15)])
    pieces = darted_edge_labels(darted, "hem")
    assert pieces == ["hem_0", "hem_1", "hem_2"]
    assert sum(_lengths(darted, pieces)) == pytest.approx(0.4 - 2 * 0.03, abs=1e-9)
    assert _lengths(darted, pieces) == pytest.approx([0.105, 0.13, 0.105], abs=1e-9)
    legs_in, legs_out = _lengths(darted, ["dart_0_in", "dart_1_in"]), _lengths(darted, ["dart_0_out", "dart_1_out"])
    assert legs_in == pytest.approx(legs_out) and legs_in[0] == pytest.approx(np.hypot(0.015, 0.15))
    # the point is where the dart's centre line reaches its height; the panel lost the two wedges' area
    point = darted.corners_m[darted.edges[[e.label for e in darted.edges].index("dart_0_in")].end]
    assert point == pytest.approx([-0.08, 0.15])
    assert darted.area_m2() == pytest.approx(0.4 * 0.4 - 2 * 0.5 * 0.03 * 0.15, rel=1e-6)
    # each dart's legs are sewn to each other, mouth to mouth (reverse: in's start meets out's end)
    assert [(s.a, s.b, s.reverse) for s in closing] == [
        (edge(darted, f"dart_{n}_in"), edge(darted, f"dart_{n}_out"), True) for n in (0, 1)]


def test_darts_too_narrow_too_near_an_end_or_too_short_are_left_out_and_a_point_stays_under_the_top():
    box = _box(top_v_m=0.12)
    _, none = with_darts(box, "hem", [Dart(0.0, 0.005, 0.08), Dart(0.18, 0.03, 0.08), Dart(0.0, 0.03, 0.04)])
    assert none == ()
    # asked 0.15 high under a top at 0.12: the point sits DART_POINT_CLEARANCE_M under it
    darted, closing = with_darts(box, "hem", [Dart(0.0, 0.03, 0.15)])
    point = darted.corners_m[darted.edges[[e.label for e in darted.edges].index("dart_0_in")].end]
    assert len(closing) == 1 and point[1] == pytest.approx(0.08)
    with pytest.raises(ValueError, match="side_p"):
        with_darts(box, "side_p", [Dart(0.2, 0.03, 0.08)])


def test_a_darted_pattern_keeps_its_other_stitches_on_their_edges():
    a, b = _box("a"), _box("b")
    pattern = Pattern("test", (a, b), (stitch(a, "side_p", b, "side_m"), stitch(a, "top", b, "top")))
    darted = darted_pattern(pattern, {"a": [Dart(0.0, 0.03, 0.15)]}, "hem")
    da = darted.panel("a")
    labels = [(darted.panel(s.a.panel).edges[s.a.edge].label, darted.panel(s.b.panel).edges[s.b.edge].label)
              for s in darted.stitches]
    assert labels == [("side_p", "side_m"), ("top", "top"), ("dart_0_in", "dart_0_out")]
    assert darted.panel("b") is b and len(da.edges) == len(a.edges) + 3


def _dress(prompt: str, body, seed: int = 0):
    spec = parse_prompt(prompt)
    design = design_from_spec(spec, seed)
    return design, cut_pattern(design, spec, body, seed)


def _waist_seam(pattern) -> list[tuple[float, float]]:
    """(bodice piece, skirt piece) lengths of every stitch of the waist seam (the bodice's hem labels are gone:
    sewn, they are no opening)."""
    out = []
    for st in pattern.stitches:
        a, b = pattern.panel(st.a.panel), pattern.panel(st.b.panel)
        if b.name.startswith("skirt_") and b.edges[st.b.edge].label.startswith("top_0"):
            out.append((a.edge_length_m(st.a.edge), b.edge_length_m(st.b.edge)))
    return out


@pytest.mark.parametrize("prompt, fit", [("a blue dress", "regular"), ("a red bodycon dress", "tight"),
                                         ("a blue shirt dress", "regular")])
def test_a_fitted_dress_bodice_is_darted_to_the_waist_and_its_skirt_to_the_darted_hem(prompt, fit, body):
    design, pattern = _dress(prompt, body)
    assert design.fit == fit
    fronts = [p for p in pattern.panels if p.name in ("front", "front_l", "front_r")]
    darts = sum(1 for p in fronts for e in p.edges if e.label.endswith("_in") and e.label.startswith("dart_"))
    assert darts == 2, [e.label for p in fronts for e in p.edges]
    back = pattern.panel("back")
    assert {e.label for e in back.edges} >= {"dart_0_in", "dart_1_in"}
    # the bodice's sewn hem, front and back, is the waist and its ease; the skirt's top is cut to it, piece by
    # piece (a whole panel's hem is three pieces between two darts, the buttoned front's five)
    seam = np.array(_waist_seam(pattern))
    assert len(seam) == (8 if "shirt" in prompt else 6)
    assert seam[:, 0].sum() == pytest.approx(body.measurements.waist_girth_m + WAIST_EASE_M[fit], abs=0.003)
    assert seam[:, 0] == pytest.approx(seam[:, 1], abs=1e-4)


def test_a_loose_dress_is_undarted(body):
    design, pattern = _dress("a loose white dress", body)
    assert design.fit == "loose"
    assert not [e for p in pattern.panels for e in p.edges if e.label.startswith("dart_")]


def test_a_belted_dress_is_darted_and_its_belt_starts_across_the_darts_wedges(body):
    """The belt is placed through its host's pattern coordinates; over a dart's wedge (no host cloth there) the
    nearest face put several belt vertices on one point of the wedge's side, and the cloth engine refused the
    mesh ("expected 7052 edge parameter values, got 7054": it drops a triangle with no area and counts its bending
    edges without it). Each starts between the wedge's two sides instead."""
    from pipeline.pattern.mesh import mesh_pattern
    from pipeline.pattern.place import place_panels

    design, pattern = _dress("a red belted dress", body)
    assert design.belt
    darts = [e.label for p in pattern.panels for e in p.edges if e.label.startswith("dart_") and e.label.endswith("_in")]
    assert len(darts) == 4, darts
    from pipeline.presets import get_preset

    meshes, _ = mesh_pattern(pattern, get_preset("draft").template.vertex_budget)
    placed = place_panels(pattern, meshes, body)
    for k, p in enumerate(pattern.panels):
        if p.name.startswith("belt"):
            corners = placed[k][meshes[k].faces]
            area = 0.5 * np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]), axis=1)
            assert area.min() > 1e-6, p.name


def _side_seam(pattern, name: str, label: str) -> np.ndarray:
    p = pattern.panel(name)
    return p.edge_polyline([e.label for e in p.edges].index(label), 65)


def test_a_tight_top_has_side_seams_curved_in_to_the_waist_and_a_regular_one_straight(body):
    m = body.measurements
    design, fitted = _dress("a fitted white blouse", body)
    assert design.fit == "tight"
    seam = _side_seam(fitted, "front", "side_p")
    # its narrowest point is at the waist and the waist's half width with ease, a quarter panel's share
    narrow = seam[np.argmin(seam[:, 0])]
    assert narrow[0] == pytest.approx(0.25 * (m.waist_girth_m + design.ease_m), abs=0.004)
    assert narrow[1] == pytest.approx(m.heights_m["waist"], abs=0.04)
    assert seam[0, 0] - narrow[0] > 0.04 and seam[-1, 0] - narrow[0] > 0.03
    # the back's seam it is sewn to is the same curve
    back = _side_seam(fitted, "back", "side_m")[::-1]
    assert back[:, 0] == pytest.approx(-seam[:, 0], abs=1e-9) and back[:, 1] == pytest.approx(seam[:, 1], abs=1e-9)
    _, regular = _dress("a white blouse", body)
    straight = _side_seam(regular, "front", "side_p")
    assert not regular.panel("front").edges[1].control_m and np.ptp(np.diff(straight[:, 0])) < 1e-12
