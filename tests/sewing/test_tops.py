"""Tops with components, sewn on the cloth engine at the draft budget, each once for the module: the issue's
checks on every one (one piece, its openings, angles, no self- or body intersections, stitches closed), and what
the words put in the mesh (a hood over the head, a collar standing up off the neckline, buttons and zip teeth
proud of the cloth, a puff sleeve's gathered cap, raglan sleeves reaching the neckline, a turtleneck's closed
tube, spaghetti straps over the shoulders, a shirt dress's placket and collar, a double-breasted coat's two rows
of buttons, a t-shirt's chest pocket, a hoodie's kangaroo pocket across the belly, the lapels of a blazer and of
the double-breasted coat turned back over the chest with a fall collar lying over the shoulders, meeting at the
notch, a halter top's and a halter dress's strap round the back of the neck carrying the front, shoulders bare and
the back cut low, an off-shoulder blouse's and dress's neckline round the upper arms under bare shoulders, held up by
its casing, a trench coat's and a dress's belt round the waist, cinching it in, a dress bodice darted close round the
waist). Styles that need no sewing to show (mandarin, bell) are checked on the cut."""

import json

import numpy as np
import pytest

from pipeline.cloth.contact_check import cloth_crosses
from pipeline.parse.parser import parse_prompt
from pipeline.pattern.cut import cut_pattern
from pipeline.pattern.design import KIND_EXAMPLES, design_from_spec
from pipeline.pattern.sewing import expected_openings, pattern_stitches
from pipeline.presets import get_preset
from pipeline.template.checks import template_metrics
from pipeline.template.sewn import sew_template

from .panels import distance_to_panel_m, neck_edge_sag_m, over_the_shoulders

PROMPTS = {
    "shirt": KIND_EXAMPLES["shirt"],
    "polo": KIND_EXAMPLES["polo"],
    "blouse": "a white silk blouse with puff sleeves and a peter pan collar",
    "vest": KIND_EXAMPLES["vest"],
    "hoodie": "a grey zip-up hoodie",
    "raglan": "a grey raglan sweatshirt",
    "turtleneck": "a black turtleneck sweater",
    "camisole": "a white silk camisole",
    "shirt dress": "a blue shirt dress",
    "double-breasted": "a navy double-breasted coat",
    "chest pocket": "a blue t-shirt with a pocket",
    "blazer": "a black blazer",
    "kangaroo": "a grey hoodie with a kangaroo pocket",
    "halter top": "a red halter top",
    "halter dress": "a black halter dress",
    "off-shoulder blouse": "a white off-shoulder blouse",
    "off-shoulder dress": "a black off-the-shoulder dress",
    "trench coat": "a beige trench coat with a belt",
    "belted dress": "a red belted dress",
    "circle dress": "a black circle dress",
}
OPENINGS = {
    "shirt": ["arm_l", "arm_r", "hem", "neck"], "polo": ["arm_l", "arm_r", "hem", "neck"],
    "blouse": ["arm_l", "arm_r", "hem", "neck"], "vest": ["arm_l", "arm_r", "hem", "neck"],
    "hoodie": ["arm_l", "arm_r", "hem", "hood", "pocket_pouch_l", "pocket_pouch_r"],
    "raglan": ["arm_l", "arm_r", "hem", "neck"], "turtleneck": ["arm_l", "arm_r", "hem", "neck"],
    "camisole": ["arm_l", "arm_r", "hem", "neck"], "shirt dress": ["arm_l", "arm_r", "hem", "neck"],
    "double-breasted": ["arm_l", "arm_r", "hem", "neck"],
    "chest pocket": ["arm_l", "arm_r", "hem", "neck", "pocket_chest"],
    "blazer": ["arm_l", "arm_r", "front"],
    "kangaroo": ["arm_l", "arm_r", "hem", "hood", "pocket_pouch_l", "pocket_pouch_r"],
    # a halter's strap is sewn to the front's top edge at both ends: the armholes and the low back's top are one loop
    "halter top": ["armholes", "hem", "neck"], "halter dress": ["armholes", "hem", "neck"],
    # the casing's top is the neck; the panels' top edges are sewn to it
    "off-shoulder blouse": ["arm_l", "arm_r", "hem", "neck"], "off-shoulder dress": ["arm_l", "arm_r", "hem", "neck"],
    # each half of a belt is sewn on at its two carriers: its edges and the carriers' loose sides are one loop
    "trench coat": ["arm_l", "arm_r", "belt_back", "belt_front", "front"],
    "belted dress": ["arm_l", "arm_r", "belt_back", "belt_front", "hem", "neck"],
    "circle dress": ["arm_l", "arm_r", "hem", "neck"],
}
KINDS = {"kangaroo": "hoodie", "raglan": "sweatshirt", "turtleneck": "sweatshirt", "camisole": "tank top", "shirt dress": "dress",
         "double-breasted": "coat", "chest pocket": "t-shirt", "blazer": "jacket", "halter top": "tank top",
         "halter dress": "sleeveless dress", "off-shoulder blouse": "blouse", "off-shoulder dress": "dress",
         "trench coat": "coat", "belted dress": "dress", "circle dress": "dress"}
"""The pattern kind of the prompts that are components, not kinds of their own."""


@pytest.fixture(scope="module")
def sewn(body):
    """Each kind sewn once at the draft preset's budget (about 20 s each on a quiet core)."""
    config = get_preset("draft").template
    out = {}
    for kind, prompt in PROMPTS.items():
        spec = parse_prompt(prompt)
        out[kind] = (spec, sew_template(spec, 0, config, body))
    return out


def _welded(t, panel: str, local: np.ndarray) -> np.ndarray:
    """Garment vertex ids of a panel's mesh vertices."""
    i = t.pattern.panel_index(panel)
    offsets = np.cumsum([0] + [len(m.uv_m) for m in t.sewn.meshes])
    return t.sewn.garment.vertex_map[offsets[i] + np.asarray(local)]


def _edge_ids(t, panel: str, label_prefix: str) -> np.ndarray:
    i = t.pattern.panel_index(panel)
    edges = [k for k, e in enumerate(t.pattern.panels[i].edges) if e.label.startswith(label_prefix)]
    return np.unique(np.concatenate([_welded(t, panel, t.sewn.meshes[i].edge_vertices[k]) for k in edges]))


def _stand_off_m(t, ids: np.ndarray, radius_m: float = 0.02, exclude: np.ndarray | None = None) -> float:
    """Distance of the points ``ids`` from the plane of the cloth around them (their neighbours on the placket
    and the fronts within ``radius_m``, themselves and ``exclude`` left out: a collar standing just above the
    top button is not the cloth it sits on)."""
    v, g = t.sewn.garment.vertices_m, t.sewn.garment
    on = [t.pattern.panel_index(p.name) for p in t.pattern.panels if p.name in ("placket", "front_l", "front_r")]
    centre = v[ids].mean(axis=0)
    near = (np.linalg.norm(v - centre, axis=1) < radius_m) & np.isin(g.panel_id, on)
    near[ids] = False
    if exclude is not None:
        near[exclude] = False
    ring = v[near]
    mean = ring.mean(axis=0)
    normal = np.linalg.svd(ring - mean)[2][-1]
    return float(np.abs((v[ids] - mean) @ normal).mean())


@pytest.mark.slow
@pytest.mark.parametrize("kind", sorted(PROMPTS))
def test_a_sewn_top_passes_the_checks_with_its_openings(kind, sewn, body):
    spec, t = sewn[kind]
    assert t.metrics["kind"] == KINDS.get(kind, kind)
    m = template_metrics(body, t.vertices, t.faces, [o.label for o in t.openings], spec.category)
    assert m["manifold_with_boundary"], "one connected piece whose boundary is its openings"
    assert sorted(m["opening_labels"]) == OPENINGS[kind] == expected_openings(t.pattern)
    assert m["min_angle_deg"] >= 20.0 and m["degenerate_faces"] == 0
    assert m["self_intersections"] == 0
    assert not cloth_crosses(t.vertices, t.faces, body.vertices, body.faces)
    g, offsets = t.sewn.garment, np.cumsum([0] + [len(x.uv_m) for x in t.sewn.meshes])
    for s in pattern_stitches(t.pattern, t.sewn.meshes):
        a, b = g.vertex_map[offsets[s.panel_a] + s.a], g.vertex_map[offsets[s.panel_b] + s.b]
        assert np.max(np.linalg.norm(g.vertices_m[a] - g.vertices_m[b], axis=1)) <= 1e-3


@pytest.mark.slow
def test_a_double_breasted_coat_is_closed_by_two_rows_of_buttons_on_its_overlap(sewn):
    """The coat's fronts overlap by 10 cm (the placket strip, hem to neck: no ``front`` opening, as the checks
    above say) and carry 4-6 buttons in two rows, each a disc proud of the cloth, the rows 6 cm apart across the
    centre front of the settled coat (a single-breasted placket's one row is on its centre line)."""
    _, t = sewn["double-breasted"]
    assert t.metrics["design"]["closure"] == "double_breasted"
    placket = t.pattern.panel("placket")
    assert abs(np.ptp(placket.corners_m[:, 0]) - 0.10) < 1e-9
    assert len(placket.buttons) == t.metrics["design"]["buttons"] in (4, 6)
    mesh = t.sewn.meshes[t.pattern.panel_index("placket")]
    centres = {}
    for button, local in zip(placket.buttons, mesh.button_vertices):
        ids = _welded(t, "placket", local)
        off = _stand_off_m(t, ids, 0.025)
        assert 0.6 * button.thickness_m < off < 1.6 * button.thickness_m, off
        centres.setdefault(round(button.v_m, 4), []).append(t.sewn.garment.vertices_m[ids[0]])
    assert len(centres) == len(placket.buttons) // 2
    for pair in centres.values():
        # the two buttons of a pair sit either side of the centre front, as far apart as they were cut
        apart = np.linalg.norm(pair[0] - pair[1])
        assert 0.045 < apart < 0.07 and pair[0][0] * pair[1][0] < 0, (apart, pair)


@pytest.mark.slow
def test_a_chest_pocket_is_a_layer_on_the_left_chest_with_its_mouth_at_the_top(sewn, body):
    """The t-shirt's pocket is its own meshed panel sewn onto the front: on the body's left (+X) front (+Z) at the
    chest, a layer of cloth over the front it is sewn to, its mouth the opening ``pocket_chest`` along its top."""
    _, t = sewn["chest pocket"]
    v, g = t.vertices, t.sewn.garment
    pocket = g.panel_id == t.pattern.panel_index("pocket_chest")
    assert pocket.sum() >= 20, "a pocket is a meshed panel, not paint"
    centre = v[pocket].mean(axis=0)
    heights = body.measurements.heights_m
    assert centre[0] > 0.04 and centre[2] > 0.0 and heights["armpit"] - 0.1 < centre[1] < heights["shoulder"], centre
    d = body.distance_query().signed_distance(v)
    under = (g.panel_id == t.pattern.panel_index("front")) & (np.linalg.norm(v - centre, axis=1) < 0.05)
    gap = np.median(d[pocket]) - np.median(d[under])
    assert 0.001 < gap < 0.03, f"the pocket is {gap * 1000:.1f} mm over the front"
    # the mouth's loop runs along the pocket's open top (and round it, as a patch pocket's does: tests/sewing's
    # trousers' pockets), the top 4 cm or more above the pocket's middle
    mouth = next(o for o in t.openings if o.label == "pocket_chest")
    panel, mesh = t.pattern.panel("pocket_chest"), t.sewn.meshes[t.pattern.panel_index("pocket_chest")]
    top = np.concatenate([_welded(t, "pocket_chest", mesh.edge_vertices[k])
                          for k in panel.placement.params["open_edges"]])
    assert set(top.tolist()) <= set(np.asarray(mouth.loop).tolist())
    assert v[top, 1].min() > centre[1] + 0.04, (v[top, 1].min(), centre[1])


@pytest.mark.slow
def test_a_kangaroo_pocket_is_a_pouch_on_the_belly_with_a_hand_opening_each_side(sewn, body):
    """The hoodie's pouch and its back are meshed panels lying on the front's outside across the belly (cut 4-22 cm
    above the hem, centred), the back between the front and the pouch, each a layer of cloth (a few mm) over the
    one under it; the two slanted sides are two openings, ``pocket_pouch_l`` on the body's left (+X) and
    ``pocket_pouch_r`` on its right, each running up the pouch's height. A zip-up hoodie's pouch is two halves,
    one on each front, clear of the zip."""
    _, t = sewn["kangaroo"]
    v, g = t.vertices, t.sewn.garment
    pouch = g.panel_id == t.pattern.panel_index("pocket_pouch")
    back = g.panel_id == t.pattern.panel_index("pocket_pouch_back")
    assert pouch.sum() >= 40 and back.sum() >= 40, "a pouch is meshed panels, not paint"
    hem_y = np.median(v[_edge_ids(t, "front", "hem"), 1])
    above_hem = v[pouch, 1] - hem_y
    assert 0.02 < above_hem.min() and above_hem.max() < 0.25, (above_hem.min(), above_hem.max())
    assert abs(np.median(v[pouch, 0])) < 0.03 and np.median(v[pouch, 2]) > 0.05
    # on the front: the back a layer over the front, the pouch a layer over the back
    back_gap, pouch_gap = (np.median(distance_to_panel_m(t, v[m], "front")) for m in (back, pouch))
    assert 0.001 < back_gap < pouch_gap < 0.03, (back_gap, pouch_gap)
    assert np.percentile(distance_to_panel_m(t, v[pouch], "pocket_pouch_back"), 90) < 0.015
    hands = {o.label: o for o in t.openings if o.label.startswith("pocket_pouch")}
    assert sorted(hands) == ["pocket_pouch_l", "pocket_pouch_r"]
    for label, side in (("pocket_pouch_l", 1.0), ("pocket_pouch_r", -1.0)):
        loop = v[np.asarray(hands[label].loop)]
        assert side * loop[:, 0].mean() > 0.08, (label, loop[:, 0].mean())
        assert np.ptp(loop[:, 1]) > 0.12, (label, np.ptp(loop[:, 1]))  # it runs up the pouch's side
    # the zip-up hoodie's pouch is split by the zip: a half on each front, each a layer over its own front
    _, zipped = sewn["hoodie"]
    for side, sign in (("l", 1.0), ("r", -1.0)):
        half = zipped.sewn.garment.panel_id == zipped.pattern.panel_index(f"pocket_pouch_{side}")
        points = zipped.vertices[half]
        assert half.sum() >= 20 and (sign * points[:, 0]).min() > 0.0 and np.median(points[:, 2]) > 0.05, side
        assert 0.001 < np.median(distance_to_panel_m(zipped, points, f"front_{side}")) < 0.02, side


@pytest.mark.slow
def test_the_hood_covers_the_head_and_replaces_the_neck(sewn, body):
    _, t = sewn["hoodie"]
    g = t.sewn.garment
    hood = np.isin(g.panel_id, [t.pattern.panel_index("hood_l"), t.pattern.panel_index("hood_r")])
    neck_top = body.landmarks["neck_top"][1]
    assert np.sum(g.vertices_m[hood, 1] > neck_top) > 100, "the hood's cloth stands above the neck"
    face = next(o for o in t.openings if o.label == "hood")
    assert face.perimeter_m > 0.45 and "neck" not in [o.label for o in t.openings]


@pytest.mark.slow
def test_buttons_and_zip_teeth_stand_off_the_cloth(sewn):
    for kind in ("shirt", "polo", "vest", "shirt dress"):
        _, t = sewn[kind]
        placket = t.pattern.panel("placket")
        assert len(placket.buttons) == t.metrics["design"]["buttons"] >= 2
        mesh = t.sewn.meshes[t.pattern.panel_index("placket")]
        for button, local in zip(placket.buttons, mesh.button_vertices):
            off = _stand_off_m(t, _welded(t, "placket", local))
            assert 0.6 * button.thickness_m < off < 1.6 * button.thickness_m, (kind, off)
    _, hoodie = sewn["hoodie"]
    seam = _edge_ids(hoodie, "front_l", "front")
    inner = seam[hoodie.sewn.garment.vertices_m[seam, 1] < np.percentile(hoodie.sewn.garment.vertices_m[seam, 1], 70)]
    offs = [_stand_off_m(hoodie, np.array([i]), 0.035, exclude=seam) for i in inner[2:-2]]
    assert np.median(offs) > 0.0015, offs  # the teeth: 3 mm out of the cloth either side


@pytest.mark.slow
def test_collars_stand_or_lie_off_the_neckline(sewn, body):
    axis = body.landmarks["neck_base"]
    for kind, stands in (("shirt", True), ("polo", True), ("blouse", False), ("shirt dress", True)):
        _, t = sewn[kind]
        v = t.sewn.garment.vertices_m
        base, free = _edge_ids(t, "collar", "join"), _edge_ids(t, "collar", "neck")
        free = np.setdiff1d(free, base)
        radial = lambda ids: np.linalg.norm((v[ids] - axis)[:, [0, 2]], axis=1).mean()
        if stands:
            assert v[free, 1].mean() > v[base, 1].mean() + 0.02, kind
        else:  # a peter pan collar lies out over the shoulders
            assert radial(free) > radial(base) + 0.03, kind


@pytest.mark.slow
def test_a_puff_sleeve_gathers_its_cap_into_the_armhole(sewn):
    _, t = sewn["blouse"]
    sleeve = t.pattern.panel("sleeve_l")
    cap = sum(sleeve.edge_length_m(i) for i, e in enumerate(sleeve.edges) if e.label.startswith("cap"))
    ids = _edge_ids(t, "sleeve_l", "cap")
    v = t.sewn.garment.vertices_m
    # the sewn cap runs round the armhole: order its vertices round the arm's axis and measure
    centre = v[ids].mean(axis=0)
    local = v[ids] - centre
    basis = np.linalg.svd(local)[2][:2]
    angle = np.arctan2(local @ basis[1], local @ basis[0])
    ring = v[ids[np.argsort(angle)]]
    sewn_length = np.linalg.norm(ring - np.roll(ring, -1, axis=0), axis=1).sum()
    assert t.metrics["design"]["sleeve_style"] == "puff"
    # a set-in cap is eased in by 4% (sewn at >= 0.96x its cut); the puff's cap is held to well under that
    assert sewn_length < 0.9 * cap, (sewn_length, cap)


def _cut(prompt: str, body):
    spec = parse_prompt(prompt)
    design = design_from_spec(spec, 0)
    return design, cut_pattern(design, spec, body, 0)


def test_the_words_pick_the_tops_components(body):
    design, pattern = _cut("a white shirt with a mandarin collar", body)
    assert design.kind == "shirt" and design.collar == "mandarin" and design.cuffs
    assert {"placket", "collar", "cuff_l", "cuff_r"} <= {p.name for p in pattern.panels}
    _, shirt = _cut("a white button-down oxford shirt", body)
    assert pattern.panel("collar").corners_m[:, 1].max() < 0.6 * shirt.panel("collar").corners_m[:, 1].max()
    bell, bell_pattern = _cut("a white blouse with bell sleeves", body)
    plain, plain_pattern = _cut("a white blouse", body)
    assert bell.sleeve_style == "bell" and plain.sleeve_style == "set_in"
    hem = lambda p: p.panel("sleeve_l").edge_length_m(0)
    assert hem(bell_pattern) > 1.5 * hem(plain_pattern)
    zipped, zipped_pattern = _cut("a black zip jacket", body)
    assert zipped.closure == "zip" and not zipped.open_front and "front" not in expected_openings(zipped_pattern)
    hooded, _ = _cut("a navy hoodie", body)
    assert hooded.hood and not any("hood" in n for n in hooded.notes)
    assert not design_from_spec(parse_prompt("a hoodie with no hood"), 0).hood
    raglan, _ = _cut("a raglan t-shirt", body)
    assert raglan.sleeve_style == "raglan" and not raglan.notes
    assert design_from_spec(parse_prompt("a grey long-sleeve shirt"), 0).kind == "long-sleeve shirt"
    assert design_from_spec(parse_prompt("a white cotton t-shirt"), 0).kind == "t-shirt"


def _welded_ids(t, panel: str) -> set[int]:
    i = t.pattern.panel_index(panel)
    return set(_welded(t, panel, np.arange(len(t.sewn.meshes[i].uv_m))).tolist())


@pytest.mark.slow
def test_raglan_sleeves_run_up_to_the_neckline(sewn, body):
    _, t = sewn["raglan"]
    assert t.metrics["design"]["sleeve_style"] == "raglan"
    g, names = t.sewn.garment, [p.name for p in t.pattern.panels]
    neck = next(o for o in t.openings if o.label == "neck")
    on_neck = [names[i] for i in g.panel_id[neck.loop]]
    assert {"sleeve_l", "sleeve_r", "front", "back"} <= set(on_neck)
    for side in ("sleeve_l", "sleeve_r"):
        ring = g.vertices_m[neck.loop[np.array(on_neck) == side]]
        assert np.ptp(ring, axis=0).max() > 0.03, "each sleeve's top is a stretch of the neckline"
    # no shoulder seam: the front and the back share only their side seams, below the armpits
    shared = np.array(sorted(_welded_ids(t, "front") & _welded_ids(t, "back")))
    assert len(shared) and g.vertices_m[shared, 1].max() < body.measurements.heights_m["armpit"]
    # the raglan seams: each sleeve meets the front and the back from the underarm up to the neck
    for side in ("sleeve_l", "sleeve_r"):
        for bodice in ("front", "back"):
            seam = np.array(sorted(_welded_ids(t, side) & _welded_ids(t, bodice)))
            assert np.ptp(g.vertices_m[seam, 1]) > 0.12, (side, bodice)


@pytest.mark.slow
def test_a_turtleneck_is_a_tall_closed_tube_round_the_neck(sewn, body):
    _, t = sewn["turtleneck"]
    assert t.metrics["design"]["collar"] == "turtleneck"
    g = t.sewn.garment
    neck = next(o for o in t.openings if o.label == "neck")
    collar = t.pattern.panel_index("collar")
    assert np.all(g.panel_id[neck.loop] == collar), "the tube's ends are sewn: its top edge is the only neck opening"
    v = g.vertices_m
    base, top = _edge_ids(t, "collar", "join"), _edge_ids(t, "collar", "neck")
    assert v[top, 1].mean() > v[base, 1].mean() + 0.045, "it stands about 2x a mandarin stand"
    # it goes round the neck, close: its top ring is longer than the neck's girth and less than 1.5x it
    neck_girth = body.measurements.neck_girth_m
    assert neck_girth < neck.perimeter_m < 1.5 * neck_girth, (neck.perimeter_m, neck_girth)


@pytest.mark.slow
def test_spaghetti_straps_hold_the_camisole_over_the_shoulders(sewn, body):
    from pipeline.pattern.library.straps import SPAGHETTI_WIDTH_M

    _, t = sewn["camisole"]
    assert t.metrics["design"]["straps"] == "spaghetti"
    g, names = t.sewn.garment, [p.name for p in t.pattern.panels]
    shoulder_y = body.measurements.heights_m["shoulder"]
    for side, arm in (("strap_l", "arm_l"), ("strap_r", "arm_r")):
        strap = t.pattern.panel(side)
        width = float(np.ptp(strap.corners_m[:, 0]))
        assert SPAGHETTI_WIDTH_M[0] <= width <= SPAGHETTI_WIDTH_M[1]
        ids = np.array(sorted(_welded_ids(t, side)))
        assert g.vertices_m[ids, 1].max() > shoulder_y, "the strap goes over the shoulder"
        loop = next(o for o in t.openings if o.label == arm).loop
        assert side in {names[i] for i in g.panel_id[loop]}, "the strap's outer side bounds the armhole"
        # sewn, the strap keeps about its cut width: its two sides' vertices at mid-length stay that far apart
        i = t.pattern.panel_index(side)
        mesh = t.sewn.meshes[i]
        mid = [np.asarray(e)[len(e) // 2] for k, e in enumerate(mesh.edge_vertices) if k in (1, 3)]
        sides = g.vertices_m[_welded(t, side, np.array(mid))]
        assert 0.6 * width < np.linalg.norm(sides[0] - sides[1]) < 1.6 * width


HALTER_FRONT_SAG_M = 0.035
"""How far the halter front's top ends may settle below their cut height (the strap stretched 18% and they fell
85 mm before it was interfaced; a tank top's front neck points settle 15 mm, seed 0)."""


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["halter top", "halter dress"])
def test_a_halter_hangs_from_the_neck_on_its_strap(kind, sewn, body):
    """The strap runs round the back of the neck and is sewn closed at the centre back; it carries the garment (the
    front's top ends stay near their cut height); the shoulders are bare and the back is cut low."""
    _, t = sewn[kind]
    assert t.metrics["design"]["straps"] == "halter"
    g, names = t.sewn.garment, [p.name for p in t.pattern.panels]
    v, neck = g.vertices_m, body.landmarks["neck_base"]
    left, right = _welded_ids(t, "strap_l"), _welded_ids(t, "strap_r")
    straps = np.array(sorted(left | right))
    behind = straps[(v[straps, 2] < neck[2] - 0.02) & (np.abs(v[straps, 1] - neck[1]) < 0.05)]
    assert len(behind) and np.ptp(v[behind, 0]) > 0.06, "the strap wraps the back of the neck"
    cb = v[sorted(left & right)]
    assert len(cb) >= 2 and np.abs(cb[:, 0]).max() < 0.01 and cb[:, 2].max() < neck[2], "the straps meet at the CB"
    bases = _edge_ids(t, "front", "strap_")
    cut_y = float(t.pattern.panel("front").corners_m[:, 1].max())
    assert np.all(v[bases, 1] > cut_y - HALTER_FRONT_SAG_M), (cut_y, v[bases, 1])
    h = body.measurements.heights_m
    # a tank top's shoulder straps lie 13.5-16 cm out from the centre up to the side neck point (86 vertices there)
    assert not np.any((np.abs(v[:, 0]) > 0.11) & (v[:, 1] > h["shoulder"] - 0.02)), "nothing over the shoulders"
    # the back is bare from the underarm up to the strap (a black tank top has 166 vertices there, seed 0)
    upper_back = (v[:, 1] > h["armpit"] - 0.03) & (v[:, 1] < neck[1] - 0.03) & (np.abs(v[:, 0]) < 0.1) & (
        v[:, 2] < neck[2] - 0.03)
    assert not np.any(upper_back), "the back is cut low"
    assert v[sorted(_welded_ids(t, "back")), 1].max() < h["armpit"] - 0.05
    panels_of = {o.label: {names[i] for i in g.panel_id[o.loop]} for o in t.openings}
    assert {"front", "strap_l", "strap_r"} <= panels_of["neck"] and "back" not in panels_of["neck"]
    assert {"front", "back", "strap_l", "strap_r"} <= panels_of["armholes"]


OFF_SHOULDER_SAG_M = 0.065
"""How far the front's and the back's top edges may settle under their cut at the centre (seed 0: blouse 31/47 mm,
dress 39/57 mm; the casing at the waistband's x10 instead of x40: dress 62/74 mm, and of the fabric's own stiffness
further still; the plain raglan sweatshirt's neckline: 26/20 mm)."""


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["off-shoulder blouse", "off-shoulder dress"])
def test_an_off_shoulder_neckline_runs_round_the_upper_arms_under_bare_shoulders(kind, sewn, body):
    """The shoulders are bare (the plain blouse covers them), the neckline (the casing's loop) runs across the
    front above the bust, round each upper arm under the shoulder point and across the back, and it is held
    there: the panels' top edges settle within OFF_SHOULDER_SAG_M of their cut and the stiff casing keeps its
    length."""
    _, t = sewn[kind]
    assert t.metrics["design"]["neckline"] == "off_shoulder"
    g, names = t.sewn.garment, [p.name for p in t.pattern.panels]
    v, h = g.vertices_m, body.measurements.heights_m
    # seed 0: none of the off-shoulder garments' vertices, 164 of the plain (puff-sleeved, collared) blouse's
    assert over_the_shoulders(body, v) == 0
    assert over_the_shoulders(body, sewn["blouse"][1].sewn.garment.vertices_m) > 50
    neck = next(o for o in t.openings if o.label == "neck")
    assert {names[i] for i in g.panel_id[neck.loop]} == {"casing"}, "the casing's top is the neckline"
    base = v[_edge_ids(t, "casing", "join")]
    for side in (1.0, -1.0):
        over_arm = base[side * base[:, 0] > 0.2]
        # round the upper arm, out past the armpit, under the shoulder point's height (1.29 m; seed 0 up to 1.28 m)
        assert len(over_arm) >= 5 and (side * over_arm[:, 0]).max() > body.landmarks["armpit_l"][0] + 0.06, side
        assert over_arm[:, 1].max() < h["shoulder"] - 0.005, (side, over_arm[:, 1].max())
    front_top = base[(np.abs(base[:, 0]) < 0.04) & (base[:, 2] > body.landmarks["chest"][2])]
    assert len(front_top) and front_top[:, 1].min() > h["chest"], "the front's top stays above the bust"
    for panel in ("front", "back"):
        assert neck_edge_sag_m(t, panel) < OFF_SHOULDER_SAG_M, (panel, neck_edge_sag_m(t, panel))
    casing = t.pattern.panel("casing")
    cut_m = casing.edge_length_m([e.label for e in casing.edges].index("neck"))
    assert cut_m < neck.perimeter_m < 1.03 * cut_m, (cut_m, neck.perimeter_m)
    # no shoulder seam: the front and the back share only their side seams, below the armpits
    shared = np.array(sorted(_welded_ids(t, "front") & _welded_ids(t, "back")))
    assert len(shared) and v[shared, 1].max() < h["armpit"]


@pytest.mark.slow
def test_a_shirt_dress_has_the_shirts_placket_and_collar(sewn):
    _, t = sewn["shirt dress"]
    names = {p.name for p in t.pattern.panels}
    assert {"placket", "collar", "skirt_front", "skirt_back"} <= names
    assert t.metrics["design"]["closure"] == "buttons" and t.metrics["design"]["collar"] == "shirt"
    # the skirt's front is sewn under the two fronts and the placket: one waist seam across all three
    skirt = _welded_ids(t, "skirt_front")
    for piece in ("front_l", "placket", "front_r"):
        assert skirt & _welded_ids(t, piece), piece


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["shirt dress", "halter dress"])
def test_a_dress_bodice_darted_to_the_waist_is_sewn_close_round_it(kind, sewn, body):
    _, t = sewn[kind]
    waist_y = body.measurements.heights_m["waist"]
    heights = np.linspace(waist_y - 0.02, waist_y + 0.02, 5)
    from pipeline.body.sections import torso_girth_m

    garment = min(torso_girth_m(t.vertices, t.faces, y) for y in heights)
    torso = min(torso_girth_m(body.vertices, body.faces, y) for y in heights)
    # "a blue dress", seed 0: its box bodice was 21 cm round the waist over the body's 69 cm, darted 8.4 cm (cut
    # with 4 cm of ease; the cloth's clearance and thickness add the rest)
    assert garment - torso < 0.12, (garment, torso)
    darts = [e.label for p in t.pattern.panels if p.name in ("front", "front_l", "front_r", "back") for e in p.edges
             if e.label.startswith("dart_") and e.label.endswith("_in")]
    assert len(darts) == 4, darts


HEM_LEVEL_LIMITS_M = {"shirt dress": (-0.02, 0.03), "halter dress": (-0.03, 0.055),
                      "off-shoulder dress": (-0.015, 0.025), "belted dress": (-0.022, 0.032)}
"""(lowest sides-minus-centre, highest spread) of each dress's hem, seed 0. Cut with a straight hem (bench.hem_level,
the same seed) they were -29.8 / 58.7 mm, -36.6 / 71.9, -22.5 / 46.8 and -33.1 / 61.9 mm; cut level -13.8 / 20.0,
-22.1 / 48.0, -7.4 / 11.5 and -15.3 / 22.8 mm (what is left is mostly the bodice's waist seam, 16 mm lower at the
sides on "a blue dress")."""


@pytest.mark.slow
@pytest.mark.parametrize("kind", sorted(HEM_LEVEL_LIMITS_M))
def test_a_flared_dress_s_hem_hangs_level(kind, sewn):
    _, t = sewn[kind]
    from pipeline.template.checks import hem_side_rise_m

    (hem,) = [o for o in t.openings if o.label == "hem"]
    rise_m, spread_m = hem_side_rise_m(t.vertices[np.asarray(hem.loop)])
    lowest_rise_m, highest_spread_m = HEM_LEVEL_LIMITS_M[kind]
    assert rise_m > lowest_rise_m and spread_m < highest_spread_m, (rise_m, spread_m)


@pytest.mark.slow
def test_a_circle_dress_hangs_its_gores_in_folds_from_the_darted_bodice(sewn, body):
    _, circle = sewn["circle dress"]
    _, shirt_dress = sewn["shirt dress"]
    hem = {k: next(o for o in t.openings if o.label == "hem") for k, t in (("circle", circle), ("a-line", shirt_dress))}
    # cut, the circle's hem is 2.4x the A-line dress's; sewn, its folds keep most of that length round the legs
    assert hem["circle"].perimeter_m > 1.8 * hem["a-line"].perimeter_m, {k: o.perimeter_m for k, o in hem.items()}
    loop = circle.vertices[np.asarray(hem["circle"].loop)]
    radius = np.hypot(loop[:, 0], loop[:, 2] - float(np.median(loop[:, 2])))
    assert radius.max() - radius.min() > 0.04, "the hem waves in and out (godets), not one smooth ring"
    waist_y = body.measurements.heights_m["waist"]
    gores = [p.name for p in circle.pattern.panels if p.name.startswith("gore_")]
    assert len(gores) == 8
    for name in gores:  # every gore hangs from the band at the waist seam, none rides up the bodice
        mesh = circle.sewn.meshes[circle.pattern.panel_index(name)]
        y = circle.vertices[_welded(circle, name, np.arange(len(mesh.uv_m))), 1]
        assert y.max() < waist_y + 0.01, (name, y.max(), waist_y)


@pytest.mark.parametrize("prompt", [
    "a grey raglan sweatshirt", "a black turtleneck sweater", "a white silk camisole", "a blue shirt dress",
    "a red strapless dress", "a black silk slip dress", "a green raglan t-shirt with a mandarin collar",
    "a grey hooded dress", "a white dress with puff sleeves and a peter pan collar", "a red shirt dress with pleats",
    "a red halter top", "a black halter dress", "a white off-shoulder blouse", "a black off-the-shoulder dress",
    "a grey off-shoulder sweater with puff sleeves", "a grey off-shoulder sweater with cuffs",
])
def test_the_new_components_cut_seams_of_matching_length(prompt, body):
    from pipeline.pattern.mesh import mesh_pattern
    from pipeline.pattern.place import place_panels

    _, pattern = _cut(prompt, body)
    for s in pattern.stitches:
        la = s.gather * pattern.panel(s.a.panel).ref_length_m(s.a)
        lb = pattern.panel(s.b.panel).ref_length_m(s.b)
        # a set-in cap is eased into its armhole (4%), a puff's gathered (35%); a raglan sleeve's edges are cut to
        # their seams' length
        eased = "sleeve" in s.a.panel + s.b.panel and pattern.design["sleeve_style"] != "raglan"
        cap = 0.4 if pattern.design["sleeve_style"] == "puff" else 0.06
        tolerance = cap * max(la, lb) if eased else max(0.002, 0.015 * max(la, lb))
        assert abs(la - lb) <= tolerance, (prompt, s, la, lb)
    meshes, _ = mesh_pattern(pattern, 1500)
    placed = place_panels(pattern, meshes, body)
    for s in pattern_stitches(pattern, meshes):
        gap = np.linalg.norm(placed[s.panel_a][s.a] - placed[s.panel_b][s.b], axis=1).max()
        assert gap < 0.15, f"{prompt}: a stitch starts {gap * 1000:.0f} mm apart"


def test_the_words_pick_raglan_turtleneck_and_straps(body):
    raglan, pattern = _cut("a grey raglan sweatshirt", body)
    assert raglan.sleeve_style == "raglan" and not any(n.startswith("raglan") for n in raglan.notes)
    front = pattern.panel("front")
    labels = {e.label for e in front.edges}
    assert {"raglan_p", "raglan_m"} <= labels and not labels & {"shoulder_p", "shoulder_m", "arm_l", "arm_r"}
    assert "neck" in {e.label for e in pattern.panel("sleeve_l").edges}
    hooded, _ = _cut("a navy raglan hoodie", body)
    assert hooded.sleeve_style == "set_in" and any(n.startswith("raglan") for n in hooded.notes)
    turtle, turtle_pattern = _cut("a black turtleneck sweater", body)
    _, mandarin_pattern = _cut("a black sweater with a mandarin collar", body)
    height = lambda p: float(np.ptp(p.panel("collar").corners_m[:, 1]))
    assert turtle.collar == "turtleneck" and height(turtle_pattern) >= 1.9 * height(mandarin_pattern)
    collar = turtle_pattern.panel("collar")
    assert any(s.a.panel == s.b.panel == "collar" for s in turtle_pattern.stitches), "the tube's ends are sewn"
    assert [e.label for e in collar.edges].count("neck") == 1
    zipped, _ = _cut("a black zip-up turtleneck sweater", body)
    assert zipped.collar == "mandarin" and any(n.startswith("turtleneck") for n in zipped.notes)
    cami, cami_pattern = _cut("a white silk camisole", body)
    assert cami.straps == "spaghetti" and {"strap_l", "strap_r"} <= {p.name for p in cami_pattern.panels}
    strapless, strapless_pattern = _cut("a red strapless dress", body)
    assert strapless.straps == "spaghetti" and strapless.kind == "sleeveless dress"
    assert any(n.startswith("strapless") for n in strapless.notes)
    assert {"strap_l", "strap_r"} <= {p.name for p in strapless_pattern.panels}
    tee, _ = _cut("a white t-shirt with spaghetti straps", body)
    assert tee.straps == "none" and any(n.startswith("straps") for n in tee.notes)


def test_the_words_cut_a_halter_on_tank_tops_and_dresses(body):
    for prompt, kind in (("a red halter top", "tank top"), ("a green halterneck top", "tank top"),
                         ("a black halter dress", "sleeveless dress"), ("a white halter-neck sundress", "sleeveless dress")):
        design, pattern = _cut(prompt, body)
        assert (design.kind, design.straps, design.sleeve) == (kind, "halter", "none"), prompt
        assert not [n for n in design.notes if n.startswith("halter")], design.notes
        front, back = pattern.panel("front"), pattern.panel("back")
        labels = {e.label for e in front.edges}
        assert {"strap_p", "strap_m"} <= labels and not labels & {"shoulder_p", "shoulder_m"}, prompt
        # the front reaches up to the base of the neck; the back is cut straight across at the underarm, far lower
        assert front.corners_m[:, 1].max() > body.measurements.heights_m["neck_base"] - 0.09
        top = back.corners_m[np.argsort(back.corners_m[:, 1])[-2:]]
        assert top[0, 1] == top[1, 1] < front.corners_m[:, 1].max() - 0.12
        assert any({s.a.panel, s.b.panel} == {"strap_l", "strap_r"} for s in pattern.stitches), "sewn at the CB"
    sleeved, _ = _cut("a blue halter dress with long sleeves", body)
    assert sleeved.straps == "halter" and sleeved.sleeve == "none"
    assert any(n.startswith("halter: the dress is sewn sleeveless") for n in sleeved.notes)
    tee, tee_pattern = _cut("a white t-shirt with a halter neck", body)
    assert tee.straps == "none" and any(n.startswith("halter: a t-shirt keeps") for n in tee.notes)
    assert "strap_l" not in {p.name for p in tee_pattern.panels}


def test_the_words_cut_an_off_shoulder_neckline_on_pullover_tops_and_dresses(body):
    for prompt, kind, sleeve in (("a white off-shoulder blouse", "blouse", "short"),
                                 ("a black off-the-shoulder dress", "dress", "short"),
                                 ("a grey off shoulder sweater", "sweatshirt", "long"),
                                 ("a red bardot top", "t-shirt", "short")):
        design, pattern = _cut(prompt, body)
        assert (design.kind, design.neckline, design.sleeve) == (kind, "off_shoulder", sleeve), prompt
        assert not [n for n in design.notes if n.startswith("off-shoulder")], design.notes
        front, sleeve_l = pattern.panel("front"), pattern.panel("sleeve_l")
        labels = {e.label for e in front.edges}
        assert {"raglan_p", "raglan_m"} <= labels and not labels & {"shoulder_p", "shoulder_m"}, prompt
        # cut straight across 3.5 cm above the armpit, below the shoulder points
        top = front.corners_m[:, 1].max()
        assert body.measurements.heights_m["armpit"] < top < body.measurements.heights_m["shoulder"] - 0.02
        assert sleeve_l.corners_m[:, 1].max() < sleeve_l.placement.params["axis_v_m"] - 0.05, "cut below the joint"
        # the casing: a closed band shorter than the path it is laid on, the panels' edges gathered onto it
        casing = pattern.panel("casing")
        joins = [s for s in pattern.stitches if s.a.panel == "casing" and s.b.panel != "casing"]
        assert {s.b.panel for s in joins} == {"front", "back", "sleeve_l", "sleeve_r"} and len(joins) == 6
        assert all(s.gather > 1.05 for s in joins), prompt
        assert any(s.a.panel == s.b.panel == "casing" for s in pattern.stitches), "its ends are sewn"
        from pipeline.body.sections import section_components, tape_length_m
        from pipeline.pattern.library.offshoulder import neckline_path_m

        # one section round the chest and both upper arms at the edge's height (1.106 m on the reference body)
        (section,) = section_components(body.vertices, body.faces, float(top))
        girth = tape_length_m(section)
        top_m = casing.edge_length_m([e.label for e in casing.edges].index("neck"))
        assert girth < top_m < 0.97 * neckline_path_m(girth), (prompt, girth, top_m)
    puffed, puffed_pattern = _cut("a white off-shoulder blouse with puff sleeves", body)
    _, plain_pattern = _cut("a white off-shoulder blouse", body)
    width = lambda p: float(np.ptp(p.panel("sleeve_l").corners_m[:, 0]))  # noqa: E731
    top = lambda p: p.panel("sleeve_l").edge_length_m([e.label for e in p.panel("sleeve_l").edges].index("neck"))  # noqa: E731
    # wider at the underarm and at the top, the fullness gathered into the casing (seed 0: top 0.349 vs 0.268 m)
    assert puffed.sleeve_style == "puff" and width(puffed_pattern) > 1.2 * width(plain_pattern)
    assert top(puffed_pattern) > 1.2 * top(plain_pattern)
    tank, _ = _cut("an off-shoulder tank top", body)
    assert (tank.kind, tank.sleeve, tank.neckline) == ("t-shirt", "short", "off_shoulder")
    assert any(n.startswith("off-shoulder: the tank top is sewn with short sleeves") for n in tank.notes)
    collared, collared_pattern = _cut("an off-shoulder blouse with a peter pan collar", body)
    assert collared.neckline == "off_shoulder" and collared.collar == "none"
    assert any(n.startswith("collar: an off-shoulder neckline") for n in collared.notes)
    assert "collar" not in {p.name for p in collared_pattern.panels}
    for prompt, kind in (("an off-shoulder white shirt", "shirt"), ("a navy off-shoulder hoodie", "hoodie"),
                         ("a long off-shoulder wool coat", "coat"), ("an off-shoulder shirt dress", "dress")):
        design = design_from_spec(parse_prompt(prompt), 0)
        assert design.kind == kind and design.neckline != "off_shoulder", prompt
        assert any(n.startswith("off-shoulder:") for n in design.notes), (prompt, design.notes)
    assert "casing" not in {p.name for p in _cut("an off-shoulder white shirt", body)[1].panels}
    refused = design_from_spec(parse_prompt("a white blouse, not off-shoulder"), 0)
    assert refused.neckline == "crew" and not [n for n in refused.notes if "off-shoulder" in n]


def test_the_guide_paints_the_coats_buttons_where_its_pattern_sews_them(sewn, tmp_path):
    """The embedded guide colours the discs the sewing raised (their pattern positions, through
    template.panels.npz), light on the navy coat, though the prompt never says "buttons"; the cloth 2 cm beside
    each button keeps the coat's colour."""
    from pipeline.geometry.normals import vertex_normals
    from pipeline.geometry.panel_chart import load_panel_chart
    from pipeline.guidance.base import GuidanceScene
    from pipeline.guidance.embedded.guide import EmbeddedGuidance
    from pipeline.template.sewn import PANELS_NAME, write_sewn_extras

    spec, t = sewn["double-breasted"]
    assert "buttons" not in spec.details
    write_sewn_extras(tmp_path, t)
    chart = load_panel_chart(tmp_path / PANELS_NAME, t.vertices, t.faces)
    assert len(chart.buttons.panel) == t.metrics["design"]["buttons"]
    openings = {o.label: np.asarray(o.loop) for o in t.openings}
    guide = EmbeddedGuidance(GuidanceScene(spec=spec, vertices_m=t.vertices, faces=t.faces, openings=openings,
                                           print_chart=chart))
    normals = vertex_normals(t.vertices, t.faces)
    placket = t.pattern.panel("placket")
    mesh = t.sewn.meshes[t.pattern.panel_index("placket")]
    for local in mesh.button_vertices:
        centre = _welded(t, "placket", local)[:1]
        beside = t.vertices[centre] + np.array([[0.0, 0.02, 0.0]])  # 2 cm up: between two rows' buttons
        on, off = guide.surface_rgb(np.vstack([t.vertices[centre], beside]), np.vstack([normals[centre]] * 2))
        assert on.mean() > 0.6 and off.mean() < 0.3, (on, off)
    assert len(placket.buttons) >= 4


def _corner(t, panel: str, a: str, b: str) -> int:
    """Garment vertex id of the corner where the panel's edges labelled ``a`` and ``b`` meet."""
    i = t.pattern.panel_index(panel)
    ends = lambda label: [set(_welded(t, panel, t.sewn.meshes[i].edge_vertices[k][[0, -1]]).tolist())
                          for k, e in enumerate(t.pattern.panels[i].edges) if e.label == label]
    shared = set.union(*ends(a)) & set.union(*ends(b))
    assert len(shared) == 1, (panel, a, b, shared)
    return shared.pop()


def _lapel_point(t, lapel: str) -> int:
    """The lapel's point: the corner of its two open edges (its top edge and its outer edge)."""
    i = t.pattern.panel_index(lapel)
    open_edges = [k for k, e in enumerate(t.pattern.panels[i].edges) if e.label != "join"]
    a, b = (set(_welded(t, lapel, t.sewn.meshes[i].edge_vertices[k][[0, -1]]).tolist()) for k in open_edges)
    (point,) = a & b
    return point


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["blazer", "double-breasted"])
def test_lapels_lie_turned_back_over_the_chest_above_the_top_button(kind, sewn, body):
    """Each lapel is its own panel sewn along its front's roll line: a layer of cloth lying over the front on the
    chest (1-25 mm over the cloth beneath, within 5 cm of the body), on its own side, above the break point (the
    double-breasted coat: above its top row of buttons), its point turned back out towards the shoulder (3 cm or
    more further from the centre than the gorge point, where the roll line ends), not standing off the chest."""
    _, t = sewn[kind]
    assert t.metrics["design"]["lapels"] == "notched" and t.metrics["design"]["collar"] == "none"
    g, v = t.sewn.garment, t.sewn.garment.vertices_m
    d = body.distance_query().signed_distance(v)
    heights = body.measurements.heights_m
    for lapel, front, side in (("lapel_l", "front_l", 1.0), ("lapel_r", "front_r", -1.0)):
        ids = np.array(sorted(_welded_ids(t, lapel)))
        assert len(ids) >= 20, "a lapel is a meshed panel"
        seam = _edge_ids(t, lapel, "join")
        free = np.setdiff1d(ids, seam)
        centre = v[free].mean(axis=0)
        assert side * centre[0] > 0.03 and centre[2] > 0.0, (lapel, centre)
        assert heights["waist"] < centre[1] < heights["shoulder"], (lapel, centre)
        assert d[free].max() < 0.05, f"{lapel} stands {d[free].max() * 1000:.0f} mm off the body"
        under = np.isin(g.panel_id, [t.pattern.panel_index(front)]) & (
            np.linalg.norm(v - centre, axis=1) < 0.05)
        gap = np.median(d[free]) - np.median(d[under])
        assert 0.001 < gap < 0.025, f"{lapel} lies {gap * 1000:.1f} mm over its front"
        suffix = "_p" if side > 0 else "_m"
        foot = _corner(t, front, "roll" + suffix, "front" if kind == "blazer" else "placket" + suffix)
        bottom = v[foot, 1]
        if kind == "double-breasted":
            mesh = t.sewn.meshes[t.pattern.panel_index("placket")]
            bottom = max(v[_welded(t, "placket", local)[0], 1] for local in mesh.button_vertices)
        assert v[ids, 1].min() > bottom - 0.005, (lapel, v[ids, 1].min(), bottom)
        gorge = _corner(t, front, "neck", "roll" + suffix)
        point = _lapel_point(t, lapel)
        assert side * (v[point, 0] - v[gorge, 0]) > 0.03, (lapel, v[point], v[gorge])
        assert d[point] < 0.04


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["blazer", "double-breasted"])
def test_the_fall_collar_lies_over_the_shoulders_and_meets_each_lapel_at_a_notch(kind, sewn, body):
    """The collar is sewn to the back neckline and the fronts' necklines down to the gorge points. At the back its
    outer edge lies 2 cm or more below its seam; all of it within 5 cm of the body and 4.5 cm of the bodice's cloth
    (turned down over it, not standing); at each
    gorge point it meets the lapel in one vertex, and the two open edges leave it apart: the lapel's point and the
    collar's nearest outer corner 2 cm or more apart at 20 deg or more, both on the garment's neck (or front)
    opening."""
    from scipy.spatial import cKDTree

    _, t = sewn[kind]
    g, v = t.sewn.garment, t.sewn.garment.vertices_m
    d = body.distance_query().signed_distance(v)
    seam, outer = _edge_ids(t, "collar", "join"), _edge_ids(t, "collar", "neck")
    outer = np.setdiff1d(outer, seam)
    # at the centre back (behind the neck's axis, within 5 cm of the mid-plane)
    back = lambda ids: ids[(v[ids, 2] < body.landmarks["neck_base"][2]) & (np.abs(v[ids, 0]) < 0.05)]
    assert len(back(outer)) >= 2 and len(back(seam)) >= 2
    assert v[back(outer), 1].mean() < v[back(seam), 1].mean() - 0.02, (v[back(outer), 1], v[back(seam), 1])
    assert d[outer].max() < 0.05 and np.median(d[outer]) < 0.03, f"the collar stands {d[outer].max() * 1000:.0f} mm off"
    # over the bodice: its outer edge within 4.5 cm of the fronts' and the back's cloth (an end standing up over the
    # shoulder, as one did before the seam turned at the side neck points, was 4.7-6 cm off it)
    bodice = np.isin(g.panel_id, [t.pattern.panel_index(n) for n in ("front_l", "front_r", "back")])
    bodice[seam] = False
    assert cKDTree(v[bodice]).query(v[outer])[0].max() < 0.045
    loop = next(o for o in t.openings if o.label == ("front" if kind == "blazer" else "neck")).loop
    collar = _welded_ids(t, "collar")
    for lapel in ("lapel_l", "lapel_r"):
        shared = collar & _welded_ids(t, lapel)
        assert len(shared) == 1, f"{lapel} and the collar meet in {len(shared)} vertices"
        notch = shared.pop()
        point = _lapel_point(t, lapel)
        corner = outer[np.argmin(np.linalg.norm(v[outer] - v[point], axis=1))]
        a, b = v[point] - v[notch], v[corner] - v[notch]
        angle = np.degrees(np.arccos(a @ b / (np.linalg.norm(a) * np.linalg.norm(b))))
        assert np.linalg.norm(v[point] - v[corner]) > 0.02 and angle > 20.0, (lapel, angle)
        assert {notch, point, int(corner)} <= set(np.asarray(loop).tolist())


@pytest.mark.parametrize("prompt", ["a black blazer", "a navy double-breasted wool coat",
                                    "a grey buttoned blazer with peak lapels"])
def test_lapels_and_their_collar_are_pattern_panels_with_stitches(prompt, body, tmp_path):
    """Cut (not sewn): the lapels and the collar are panels of pattern.json with their stitches (each lapel to
    its front's roll line, the collar to the fronts' and the back's neck edges), drawn in pattern.svg and
    pattern.dxf; every seam's two edges are one length; sewn-on placement starts each seam within 15 cm."""
    import ezdxf

    from pipeline.pattern.export import write_pattern_files
    from pipeline.pattern.export.dxf import block_name
    from pipeline.pattern.mesh import mesh_pattern
    from pipeline.pattern.place import place_panels

    design, pattern = _cut(prompt, body)
    assert design.lapels == ("peak" if "peak" in prompt else "notched")
    write_pattern_files(pattern, tmp_path)
    spec = json.loads((tmp_path / "pattern.json").read_text(encoding="utf-8"))
    panels = spec["pattern"]["panels"]
    assert {"lapel_l", "lapel_r", "collar"} <= set(panels)
    sewn_to = {}
    for a, b, *_ in spec["pattern"]["stitches"]:
        sewn_to.setdefault(a["panel"], set()).add(b["panel"])
        sewn_to.setdefault(b["panel"], set()).add(a["panel"])
    assert sewn_to["lapel_l"] == {"front_l"} and sewn_to["lapel_r"] == {"front_r"}
    assert sewn_to["collar"] == {"front_l", "front_r", "back"}
    svg = (tmp_path / "pattern.svg").read_text(encoding="utf-8")
    assert all(name in svg for name in ("lapel_l", "lapel_r", "collar"))
    blocks = {b.name for b in ezdxf.readfile(tmp_path / "pattern.dxf").blocks}
    assert {block_name(name) for name in ("lapel_l", "lapel_r", "collar")} <= blocks
    for s in pattern.stitches:
        if {"lapel_l", "lapel_r", "collar"} & {s.a.panel, s.b.panel}:
            la, lb = pattern.panel(s.a.panel).ref_length_m(s.a), pattern.panel(s.b.panel).ref_length_m(s.b)
            assert abs(la - lb) < 0.002, (s, la, lb)
    meshes, _ = mesh_pattern(pattern, 3000)
    placed = place_panels(pattern, meshes, body)
    for s in pattern_stitches(pattern, meshes):
        if {"lapel_l", "lapel_r", "collar"} & {pattern.panels[s.panel_a].name, pattern.panels[s.panel_b].name}:
            assert np.linalg.norm(placed[s.panel_a][s.a] - placed[s.panel_b][s.b], axis=1).max() < 0.15


BELT_CINCHED = 0.93
"""A belted garment's girth under its belt, over its cut girth there, at most: seed 0 settles at 0.87 (the trench
coat: 0.943 m of a 1.080 m cut) and 0.89 (the dress: 0.808 of 0.906); the same prompts without the belt, same seed,
settle at 1.04 (1.127 m) and 1.005 (0.911 m) of theirs at the same height. With the belt cut to the garment's own
width between its carriers (no cinch), the dress settled at 0.99 and the coat's belt slid 2 cm down its band."""


def _belt_band(t) -> tuple[list[int], float, float]:
    """The belt's panel indices and the height of its bottom and top edges as cut."""
    belt = [i for i, p in enumerate(t.pattern.panels) if p.name.startswith("belt_")]
    v = np.concatenate([t.pattern.panels[i].corners_m[:, 1] for i in belt])
    return belt, float(v.min()), float(v.max())


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["trench coat", "belted dress"])
def test_a_belt_lies_round_the_waist_and_cinches_the_garment_in(kind, sewn, body):
    """The belt's vertices settle within 1.5 cm of its cut band, at the body's natural waist (a dress's just above
    its waist seam, within 6 cm of it), all round the body but for the carriers' stretch at each side seam; its
    halves keep their width (interfaced: it does not roll); the garment's cloth under it is gathered in to less than
    ``BELT_CINCHED`` of its cut girth there."""
    from pipeline.body.sections import tape_length_m
    from pipeline.pattern.library.belt import garment_girth_m
    from pipeline.pattern.sewing import INTERFACED_STRETCH_SCALE, interfacing_scale

    _, t = sewn[kind]
    g, v = t.sewn.garment, t.sewn.garment.vertices_m
    belt, y0, y1 = _belt_band(t)
    waist = body.measurements.heights_m["waist"]
    assert abs(0.5 * (y0 + y1) - waist) < (0.01 if kind == "trench coat" else 0.06), (y0, y1, waist)
    on_belt = v[np.isin(g.panel_id, belt)]
    assert on_belt[:, 1].min() > y0 - 0.015 and on_belt[:, 1].max() < y1 + 0.015, (on_belt[:, 1].min(), y0)
    slab = body.vertices[np.abs(body.vertices[:, 1] - 0.5 * (y0 + y1)) < 0.01]
    slab = slab[np.abs(slab[:, 0]) < 0.2]
    cx, cz = slab[:, 0].mean(), slab[:, 2].mean()
    angle = np.sort(np.arctan2(on_belt[:, 0] - cx, on_belt[:, 2] - cz))
    widest = np.degrees(np.diff(np.concatenate([angle, angle[:1] + 2.0 * np.pi])).max())
    assert widest < 40.0, f"the belt leaves {widest:.0f} deg of the waist bare"
    assert np.all(interfacing_scale(t.pattern)[belt] == INTERFACED_STRETCH_SCALE)
    for i in belt:
        piece = t.pattern.panels[i]
        edges = [k for k, e in enumerate(piece.edges) if e.label.startswith("belt")]
        high, low = sorted(edges, key=lambda k: -piece.corners_m[piece.edges[k].start, 1])
        rise = v[_welded(t, piece.name, t.sewn.meshes[i].edge_vertices[high])][:, 1].mean() - v[
            _welded(t, piece.name, t.sewn.meshes[i].edge_vertices[low])][:, 1].mean()
        assert rise > 0.75 * (y1 - y0), f"{piece.name} stands {rise * 1000:.0f} mm of its {(y1 - y0) * 1000:.0f}"
    hosts = [t.pattern.panel_index(n) for n in ("front", "front_l", "front_r", "back", "placket")
             if n in {p.name for p in t.pattern.panels}]
    under = v[np.isin(g.panel_id, hosts) & (v[:, 1] > y0) & (v[:, 1] < y1)]
    girth, cut = tape_length_m(under[:, [0, 2]]), garment_girth_m(t.pattern, 0.5 * (y0 + y1))
    assert girth < BELT_CINCHED * cut, f"{kind}: {girth:.3f} m under the belt of a {cut:.3f} m cut"


def test_the_words_put_a_belt_on_coats_jackets_cardigans_and_dresses(body):
    """Cut (not sewn): belt, belted, sash, self-belt on the kinds that take one give a front and a back half, each
    sewn to two carrier lines as long as the belt is wide (a front in two: one carrier a quarter, the quarters
    sewn to each other); the ring it makes is at least the body's girth there plus the ease and short of the
    garment's by the cinch; a sash says it is sewn buckled; "without a belt" cuts none and says nothing; a kind
    that takes none says so."""
    from pipeline.pattern.library.belt import BELT_CINCH, BELT_EASE_M, BELT_WIDTH_M, body_girth_m, garment_girth_m
    from pipeline.pattern.place import row_extent

    for prompt, fronts in (("a beige trench coat with a belt", ("front_l", "front_r")),
                           ("a red belted dress", ("front",)), ("a blue dress with a sash", ("front",)),
                           ("a black jacket with a self-belt", ("front_l", "front_r")),
                           ("a grey cardigan with a belt", ("front_l", "front_r")),
                           ("a blue shirt dress with a belt", ("front_l", "front_r"))):
        design, pattern = _cut(prompt, body)
        assert design.belt and not [n for n in design.notes if n.startswith("belt")], (prompt, design.notes)
        pieces = [p for p in pattern.panels if p.name.startswith("belt_")]
        assert sorted(p.name for p in pieces) == sorted(["belt_back"] + [f"belt_{f}" for f in fronts]), prompt
        y0, y1 = pieces[0].corners_m[:, 1].min(), pieces[0].corners_m[:, 1].max()
        assert BELT_WIDTH_M[0] - 1e-9 <= y1 - y0 <= BELT_WIDTH_M[1] + 1e-9
        carriers = [s for s in pattern.stitches if s.a.panel.startswith("belt_") and s.b.line]
        assert sorted(s.b.panel for s in carriers) == sorted(["back", "back"] + list(fronts) * (2 // len(fronts)))
        for s in carriers:
            assert abs(pattern.panel(s.b.panel).ref_length_m(s.b) - (y1 - y0)) < 1e-9, prompt
        joins = [s for s in pattern.stitches if s.a.panel.startswith("belt_") and s.b.panel.startswith("belt_")]
        assert len(joins) == (len(fronts) == 2), prompt
        # the ring: the pieces' own lengths and the cloth at the sides between one half's carrier and the next's
        yc = 0.5 * (y0 + y1)
        sides = 0.0
        for host in ("back",) + fronts:
            lo, hi = row_extent(pattern.panel(host), np.array([yc]))
            lines = [pattern.panel(host).line(s.b.line) for s in carriers if s.b.panel == host]
            us = [float(a[0]) for a, _ in lines]
            span = (max(us) - min(us)) if len(us) == 2 else (hi[0] - us[0] if us[0] < 0 else us[0] - lo[0])
            sides += float(hi[0] - lo[0]) - span
        ring = sum(float(np.ptp(p.corners_m[:, 0])) for p in pieces) + sides
        garment = garment_girth_m(pattern, yc)
        rule = max((1.0 - BELT_CINCH) * garment, body_girth_m(body, yc) + BELT_EASE_M)
        assert abs(ring - rule) < 1e-6 and ring < 0.95 * garment, (prompt, ring, rule, garment)
    sash, _ = _cut("a blue dress with a sash", body)
    assert [n for n in sash.notes if n.startswith("sash: sewn as a belt closed at the front with a round buckle")]
    plain, plain_pattern = _cut("a beige trench coat without a belt", body)
    assert not plain.belt and not plain.notes and not any(p.name.startswith("belt") for p in plain_pattern.panels)
    for prompt, kind in (("blue jeans with a belt", "jeans"), ("a cropped jacket with a belt", "jacket"),
                         ("a white t-shirt with a belt", "t-shirt")):
        design, pattern = _cut(prompt, body)
        assert not design.belt and not any(p.name.startswith("belt") for p in pattern.panels), prompt
        assert [n for n in design.notes if n.startswith(f"belt: the {kind} ")], design.notes
