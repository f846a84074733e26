"""Dresses with full skirts (cut level, no simulation): a circle, half-circle, gathered or tiered skirt hung from a
waistband under the darted bodice, as the skirts of those kinds are cut; the words pick them and say nothing is
ignored. Sewn: test_tops' circle dress; the figures in BENCHMARKS.md, "Dresses with full skirts"."""

import numpy as np
import pytest

from pipeline.parse.parser import parse_prompt
from pipeline.pattern.cut import cut_pattern
from pipeline.pattern.design import design_from_spec
from pipeline.pattern.sewing import expected_openings


def _cut(prompt: str, body, seed: int = 0):
    spec = parse_prompt(prompt)
    design = design_from_spec(spec, seed)
    return spec, design, cut_pattern(design, spec, body, seed)


def _hem_length_m(pattern) -> float:
    return sum(p.edge_length_m(i) for p in pattern.panels for i, e in enumerate(p.edges) if e.label == "hem")


@pytest.mark.parametrize("prompt, shape, skirt_panels", [
    ("a black circle dress", "circle", 8),
    ("a navy half-circle dress with short sleeves", "half_circle", 8),
    ("a floral gathered sundress", "gathered", 2),
    ("a white tiered maxi dress", "tiered", 4),
])
def test_a_full_skirt_hangs_from_a_band_sewn_to_the_darted_bodice(prompt, shape, skirt_panels, body):
    spec, design, pattern = _cut(prompt, body)
    assert design.category == "dress" and design.skirt == shape
    assert not [n for n in spec.notes if n.startswith("ignored")], spec.notes
    names = [p.name for p in pattern.panels]
    skirt = [n for n in names if n.startswith(("gore_", "tier", "skirt_"))]
    assert len(skirt) == skirt_panels and {"band_front", "band_back"} <= set(names)
    assert expected_openings(pattern) == ["arm_l", "arm_r", "hem", "neck"]  # the band's top and bottom are sewn
    # the band's top is sewn piece by piece to the bodice's darted hem: equal lengths, each piece once
    bodice = {"front", "front_l", "front_r", "back"}
    joins = [s for s in pattern.stitches if {s.a.panel, s.b.panel} & bodice and {s.a.panel, s.b.panel} & {
        "band_front", "band_back"}]
    darts = [e.label for p in pattern.panels if p.name in bodice for e in p.edges if e.label.endswith("_in")]
    assert len(darts) == 4 and len(joins) == 6, (darts, len(joins))  # two darts a panel: three hem pieces each
    for s in joins:
        la, lb = (pattern.panel(r.panel).ref_length_m(r) for r in (s.a, s.b))
        assert abs(la - lb) < 1e-3
    # every stitch pairs edges of the length it gathers onto (the tiers and the gathered top are gathered)
    for s in pattern.stitches:
        la = s.gather * pattern.panel(s.a.panel).ref_length_m(s.a)
        lb = pattern.panel(s.b.panel).ref_length_m(s.b)
        if "sleeve" not in s.a.panel + s.b.panel:
            assert abs(la - lb) <= max(0.002, 0.015 * max(la, lb)), s


def test_a_circle_dress_s_hem_is_a_circle_s_and_wider_than_an_a_line_dress_s(body):
    _, _, circle = _cut("a black circle dress", body)
    _, _, half = _cut("a black half-circle dress", body)
    _, aline_design, aline = _cut("a black dress", body)
    assert aline_design.skirt == "a_line"
    assert _hem_length_m(circle) > 1.6 * _hem_length_m(half) > 1.6 * 0.9 * _hem_length_m(aline)
    assert _hem_length_m(circle) > 2.2 * _hem_length_m(aline)  # 3.96 m against 1.64 m
    # the gores' tops together are the band's lower edge: the bodice's sewn waist
    tops = sum(p.edge_length_m(i) for p in circle.panels if p.name.startswith("gore_") for i, e in enumerate(p.edges)
               if e.label == "top")
    band = sum(p.edge_length_m(i) for p in circle.panels if p.name.startswith("band_") for i, e in enumerate(p.edges)
               if e.label.startswith("join_"))
    assert tops == pytest.approx(band, abs=2e-3)


def test_a_full_skirt_word_is_read_and_what_is_not_sewn_is_said(body):
    _, design, _ = _cut("a red pleated circle dress", body)
    assert design.skirt == "circle" and design.pleats == 0
    assert any(n.startswith("pleats: a circle skirt is sewn without pleats") for n in design.notes)
    spec, design, _ = _cut("a red skater dress", body)
    assert design.skirt == "circle" and not spec.notes  # a skater dress: a fitted bodice over a circle skirt
    assert spec.length == "above_knee"
    _, skirt, _ = _cut("a red skater skirt", body)
    assert (skirt.kind, skirt.length) == ("circle skirt", "mini")
    spec, design, _ = _cut("a t-shirt with a tiered hem", body)
    assert design.kind == "t-shirt" and any(n.startswith("full skirt: the t-shirt is sewn without it")
                                            for n in design.notes), design.notes
    _, tiered, _ = _cut("a white tiered maxi dress", body)
    _, three, _ = _cut("a white three-tier maxi dress", body)
    assert (tiered.tiers, three.tiers) == (2, 3) and 1.3 <= tiered.gather <= 1.5


def test_a_wrap_dress_hangs_the_wrap_skirt_s_crossing_fronts_under_a_closed_bodice(body):
    spec, design, pattern = _cut("a navy wrap dress", body)
    assert design.skirt == "wrap" and not [n for n in spec.notes if n.startswith("ignored")]
    assert [n for n in design.notes if n.startswith("wrap: the dress's skirt is a wrap skirt")]
    names = [p.name for p in pattern.panels]
    assert {"skirt_overlap", "skirt_underlap", "skirt_back", "band_front", "band_back"} <= set(names)
    # the overlap's open front edge joins the hem loop: a dress's openings, no more
    assert expected_openings(pattern) == ["arm_l", "arm_r", "hem", "neck"]
    for s in pattern.stitches:
        la = s.gather * pattern.panel(s.a.panel).ref_length_m(s.a)
        lb = pattern.panel(s.b.panel).ref_length_m(s.b)
        if "sleeve" not in s.a.panel + s.b.panel:
            assert abs(la - lb) <= max(0.002, 0.015 * max(la, lb)), s
    _, plain, _ = _cut("a navy dress", body)
    assert plain.skirt == "a_line" and not [n for n in plain.notes if n.startswith("wrap")]
