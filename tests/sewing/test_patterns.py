"""Patterns cut for the reference body, before any simulation: what the prompt's words change in the panels,
stitches that pair edges of matching length, and placement that starts every stitch close to its partner."""

import numpy as np
import pytest

from pipeline.parse.parser import parse_prompt
from pipeline.pattern.cut import cut_pattern
from pipeline.pattern.design import KIND_EXAMPLES as PROMPTS, KINDS, design_from_spec
from pipeline.pattern.mesh import mesh_pattern
from pipeline.pattern.place import place_panels
from pipeline.pattern.sewing import expected_openings, pattern_stitches
from pipeline.cloth.sew import Panel, _stack, stitch_pairs, weld



def _pattern(prompt: str, body, seed: int = 0):
    spec = parse_prompt(prompt)
    design = design_from_spec(spec, seed)
    return design, cut_pattern(design, spec, body, seed)


def test_every_kind_has_a_prompt_here_and_the_prompt_gives_that_kind(body):
    assert set(PROMPTS) <= set(KINDS)
    for kind, prompt in PROMPTS.items():
        design, pattern = _pattern(prompt, body)
        assert design.kind == kind and pattern.kind == kind, prompt


@pytest.mark.parametrize("kind", sorted(PROMPTS))
def test_stitches_pair_edges_of_matching_length_and_placement_starts_them_close(kind, body):
    _, pattern = _pattern(PROMPTS[kind], body)
    for p in pattern.panels:
        assert p.area_m2() > 0, f"{p.name} is not counter-clockwise"
    for s in pattern.stitches:
        # a gathered edge is ``gather`` x the seam it is gathered onto; a pocket's edge meets a line on its host
        la = s.gather * pattern.panel(s.a.panel).ref_length_m(s.a)
        lb = pattern.panel(s.b.panel).ref_length_m(s.b)
        # a sleeve cap is eased into its armhole (4%), a puff sleeve's gathered in (35%); everything else is cut to
        # the same length within 2 mm or 1.5% (a long inseam whose two sides slant differently)
        cap = 0.4 if pattern.design.get("sleeve_style") == "puff" else 0.06
        sleeve_seam = "sleeve" in s.a.panel + s.b.panel and "cuff" not in s.a.panel + s.b.panel
        tolerance = cap * max(la, lb) if sleeve_seam else max(0.002, 0.015 * max(la, lb))
        assert abs(la - lb) <= tolerance, f"{kind}: {s} {la:.4f} vs {lb:.4f} m"
    meshes, _ = mesh_pattern(pattern, 1500)
    assert sum(len(m.uv_m) for m in meshes) <= 1500
    placed = place_panels(pattern, meshes, body)
    for s in pattern_stitches(pattern, meshes):
        gap = np.linalg.norm(placed[s.panel_a][s.a] - placed[s.panel_b][s.b], axis=1).max()
        assert gap < 0.15, f"{kind}: a stitch starts {gap * 1000:.0f} mm apart"
    # the garment's main openings (a jumpsuit's are the neck, arms and legs; a hood's face edge replaces the
    # neck), and beyond them pockets' mouths
    opened = set(expected_openings(pattern))
    assert opened & {"hem", "waist", "front", "neck", "hood"}
    assert all(label.startswith("pocket_") or label in {"hem", "waist", "front", "neck", "hood", "arm_l", "arm_r",
                                                        "leg_l", "leg_r"} for label in opened), opened


def _placed_face_areas_m2(pattern, body, vertex_budget: int) -> np.ndarray:
    """Area of each welded triangle where the panels are placed, before any simulation."""
    meshes, _ = mesh_pattern(pattern, vertex_budget)
    placed = place_panels(pattern, meshes, body)
    panels = [Panel(p.name, m.uv_m, m.faces, x) for p, m, x in zip(pattern.panels, meshes, placed)]
    start, uv, faces, panel_id, offsets = _stack(panels)
    welded = weld(start, faces, uv, panel_id, stitch_pairs(pattern_stitches(pattern, meshes), offsets))
    tri = welded.vertices_m[welded.faces]
    return 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)


@pytest.mark.parametrize(("kind", "seed", "vertex_budget"), [
    ("gathered skirt", 4, 1200), ("gathered skirt", 1, 1200), ("pleated skirt", 1, 1500)])
def test_a_folds_two_layers_are_placed_apart_so_no_triangle_starts_flat(kind, seed, vertex_budget, body):
    """A fold laid with both layers on one another put mesh points mirrored about its centre on one point: the
    engine dropped the triangles across the crest (a hole in the cloth) or refused the mesh outright ("Expected
    7104 edge parameter values, got 7106": gathered skirt seed 4 at the draft budget). 2-12 such triangles in
    each of these before."""
    _, pattern = _pattern(PROMPTS[kind], body, seed)
    assert _placed_face_areas_m2(pattern, body, vertex_budget).min() > 1e-9


def test_pleats_are_fabric_folded_into_the_panel_not_paint(body):
    _, pleated = _pattern("a red denim mini skirt with pleats", body)
    _, plain = _pattern("a red denim pencil mini skirt", body)
    front, plain_front = pleated.panel("skirt_front"), plain.panel("skirt_front")
    assert len(front.folds) >= 4 and not plain_front.folds
    intake = sum(f.u_to_m - f.u_from_m for f in front.folds)
    top_width = front.corners_m[:, 0].max() - front.corners_m[:, 0].min()
    assert intake > 0.15 and top_width > 2 * 0.25 * (body.measurements.waist_girth_m) + 0.9 * intake - 0.05
    # every pleat is closed at the waist as a tuck: its two halves of the top edge are sewn to each other
    tucks = [s for s in pleated.stitches if s.a.panel == s.b.panel == "skirt_front"]
    assert len(tucks) == len(front.folds)


def test_words_change_the_cut(body):
    _, wide = _pattern("wide-leg trousers", body)
    _, slim = _pattern("slim trousers", body)
    hem = lambda p: p.panel("front_l").edge_length_m([e.label for e in p.panel("front_l").edges].index("leg_l"))
    assert hem(wide) > 1.4 * hem(slim)
    _, v = _pattern("a white v-neck t-shirt", body)
    _, crew = _pattern("a white t-shirt", body)
    drop = lambda p: p.panel("front").corners_m[:, 1].max() - p.panel("front").corners_m[5, 1]
    assert drop(v) > drop(crew) + 0.05
    _, cardigan = _pattern("a beige knit cardigan", body)
    assert {"front_l", "front_r"} <= {p.name for p in cardigan.panels} and "front" in expected_openings(cardigan)
    _, tank = _pattern("a black tank top", body)
    assert not any(p.name.startswith("sleeve") for p in tank.panels)
    assert {"arm_l", "arm_r"} <= set(expected_openings(tank))


def test_another_seed_varies_the_garment_within_the_words(body):
    a, pa = _pattern("a red denim mini skirt with pleats", body, seed=0)
    b, pb = _pattern("a red denim mini skirt with pleats", body, seed=1)
    assert a.kind == b.kind == "pleated skirt" and a.pleats >= 4 and b.pleats >= 4
    assert (a.pleats, round(a.flare, 3)) != (b.pleats, round(b.flare, 3))
    again = _pattern("a red denim mini skirt with pleats", body, seed=0)[1]
    assert np.array_equal(again.panel("skirt_front").corners_m, pa.panel("skirt_front").corners_m)


def test_the_pattern_is_cut_to_the_body_measurements(body):
    from pipeline.body import load_body
    from pipeline.body.shape import BodyShape

    bigger = load_body(BodyShape(weight=1.0))
    _, small = _pattern("a pair of khaki trousers", body)
    _, large = _pattern("a pair of khaki trousers", bigger)
    waist = lambda p: p.panel("band_front").edge_length_m(3) + p.panel("band_back").edge_length_m(3)
    assert bigger.measurements.waist_girth_m > body.measurements.waist_girth_m + 0.04
    assert waist(large) - waist(small) == pytest.approx(
        bigger.measurements.waist_girth_m - body.measurements.waist_girth_m, abs=0.005)
    assert large.measurements["waist_girth_m"] == pytest.approx(bigger.measurements.waist_girth_m, abs=1e-3)


def test_a_leg_that_ends_on_the_thigh_is_cut_no_tighter_than_the_thigh_there(body):
    """Shorts' legs taper as a full-length leg's did (to 0.62 of the thigh at the crotch): a 0.34 m hem on a
    ~0.5 m mid-thigh pinched the cloth between the thighs (seeds 2 and 4 crossed them). The hem now clears the
    thigh it ends on, measured here on the body's own vertices (the convex girth of the left leg's slab)."""
    from scipy.spatial import ConvexHull

    for seed in range(5):
        _, shorts = _pattern("denim shorts", body, seed)
        front, back = shorts.panel("front_l"), shorts.panel("back_l")
        hem = sum(p.edge_length_m([e.label for e in p.edges].index("leg_l")) for p in (front, back))
        hem_y = front.corners_m[0, 1]
        v = body.vertices
        slab = v[(np.abs(v[:, 1] - hem_y) < 0.005) & (v[:, 0] > 0.02) & (v[:, 0] < 0.25)][:, [0, 2]]  # not the hand
        assert hem > ConvexHull(slab).area + 0.04, f"seed {seed}: a {hem:.3f} m hem at {hem_y:.2f} m"


@pytest.mark.parametrize("prompt", ["a grey hoodie with a kangaroo pocket", "a black sweatshirt with a pouch pocket"])
def test_a_pouch_pocket_is_cut_across_the_belly_and_welds_into_two_hand_openings(prompt, body):
    """The pouch is cut on the front 4-22 cm above the hem, its bottom 60% of the front's width, its top narrower
    (the sides slant: the hand openings). Welded where it is placed, the garment is one oriented 2-manifold and each
    hand opening its own boundary loop: the pouch's back, sewn to the loose side of the two seams, closes the slits
    that would otherwise join them into one."""
    from pipeline.cloth.sew import SewnGarment
    from pipeline.geometry.topology import manifold_report
    from pipeline.pattern.place import row_extent
    from pipeline.pattern.sewing import label_openings

    design, pattern = _pattern(prompt, body)
    assert design.pockets == "pouch"
    front, pouch = pattern.panel("front"), pattern.panel("pocket_pouch")
    hem = front.corners_m[:, 1].min()
    bottom, top = pouch.corners_m[:, 1].min(), pouch.corners_m[:, 1].max()
    assert (bottom - hem, top - hem) == pytest.approx((0.04, 0.22), abs=1e-9)
    lo, hi = row_extent(front, np.array([bottom]))
    widths = [np.ptp(pouch.corners_m[np.isclose(pouch.corners_m[:, 1], v), 0]) for v in (bottom, top)]
    assert widths[0] == pytest.approx(0.6 * (hi[0] - lo[0])) and widths[1] < widths[0] - 0.05
    meshes, _ = mesh_pattern(pattern, 3000)
    placed = place_panels(pattern, meshes, body)
    panels = [Panel(p.name, m.uv_m, m.faces, x) for p, m, x in zip(pattern.panels, meshes, placed)]
    start, uv, faces, panel_id, offsets = _stack(panels)
    welded = weld(start, faces, uv, panel_id, stitch_pairs(pattern_stitches(pattern, meshes), offsets))
    report = manifold_report(welded.vertices_m, welded.faces)
    assert report["components"] == 1 and report["non_manifold_edges"] == report["misoriented_edges"] == 0
    assert report["single_fan_vertices"]
    garment = SewnGarment(welded.vertices_m, welded.faces, welded.panel_id, welded.face_uv_m, 0.0, 0,
                          welded.vertex_map, welded.face_panel)
    labels = sorted(label for label, _ in label_openings(pattern, meshes, garment))
    assert labels == expected_openings(pattern) and {"pocket_pouch_l", "pocket_pouch_r"} <= set(labels)
