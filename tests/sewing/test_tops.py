"""Tops with components, sewn on the cloth engine at the draft budget, each once for the module: the issue's
checks on every one (one piece, its openings, angles, no self- or body intersections, stitches closed), and what
the words put in the mesh (a hood over the head, a collar standing up off the neckline, buttons and zip teeth
proud of the cloth, a puff sleeve's gathered cap). Styles that need no sewing to show (mandarin, bell) are
checked on the cut."""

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

PROMPTS = {
    "shirt": KIND_EXAMPLES["shirt"],
    "polo": KIND_EXAMPLES["polo"],
    "blouse": "a white silk blouse with puff sleeves and a peter pan collar",
    "vest": KIND_EXAMPLES["vest"],
    "hoodie": "a grey zip-up hoodie",
}
OPENINGS = {
    "shirt": ["arm_l", "arm_r", "hem", "neck"], "polo": ["arm_l", "arm_r", "hem", "neck"],
    "blouse": ["arm_l", "arm_r", "hem", "neck"], "vest": ["arm_l", "arm_r", "hem", "neck"],
    "hoodie": ["arm_l", "arm_r", "hem", "hood"],
}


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
    assert t.metrics["kind"] == kind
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
    for kind in ("shirt", "polo", "vest"):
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
    for kind, stands in (("shirt", True), ("polo", True), ("blouse", False)):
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
    assert any(n.startswith("raglan") for n in raglan.notes)
    assert design_from_spec(parse_prompt("a grey long-sleeve shirt"), 0).kind == "long-sleeve shirt"
    assert design_from_spec(parse_prompt("a white cotton t-shirt"), 0).kind == "t-shirt"
