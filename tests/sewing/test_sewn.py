"""Garments sewn on the cloth engine: the template checks on the sewn mesh, seams closed, pattern UVs, and the
prompt's words in the geometry (pleats fold the hem). Small vertex budgets: the physics is the same, the
seconds are fewer."""

import json

import numpy as np
import pytest

from pipeline.cloth.contact_check import cloth_crosses
from pipeline.parse.parser import parse_prompt
from pipeline.presets import TemplateConfig
from pipeline.template.checks import template_metrics
from pipeline.template.sewn import sew_template

pytestmark = pytest.mark.slow
BUDGET = 2000


def _sew(prompt: str, body, seed: int = 0, budget: int = BUDGET):
    spec = parse_prompt(prompt)
    return spec, sew_template(spec, seed, TemplateConfig(vertex_budget=budget), body)


def _edge_ratio(t) -> np.ndarray:
    """3D length over pattern length of every face edge (1 = the cloth sits at its cut size)."""
    g = t.sewn.garment
    tri, uv = g.vertices_m[g.faces], g.face_uv_m
    l3 = np.linalg.norm(tri - np.roll(tri, -1, axis=1), axis=2)
    l2 = np.linalg.norm(uv - np.roll(uv, -1, axis=1), axis=2)
    return (l3 / np.maximum(l2, 1e-9)).ravel()


@pytest.mark.parametrize("prompt, openings, budget", [
    ("a white cotton t-shirt", ["arm_l", "arm_r", "hem", "neck"], BUDGET),
    ("a pair of khaki trousers", ["leg_l", "leg_r", "waist"], BUDGET),
    # at 2000 vertices the open front's corner kept a 17 deg triangle; the draft preset's own budget sews it clean
    ("a beige knit cardigan", ["arm_l", "arm_r", "front"], 3000),
])
def test_a_sewn_garment_passes_the_template_checks(prompt, openings, budget, body):
    spec, t = _sew(prompt, body, budget=budget)
    m = template_metrics(body, t.vertices, t.faces, [o.label for o in t.openings], spec.category)
    assert m["manifold_with_boundary"], "one connected piece whose boundary is its openings"
    assert sorted(m["opening_labels"]) == openings
    assert m["min_angle_deg"] >= 20.0 and m["degenerate_faces"] == 0
    assert m["self_intersections"] == 0
    assert not cloth_crosses(t.vertices, t.faces, body.vertices, body.faces)
    assert m["vertex_count"] <= budget
    # every stitch is closed: each stitched pair of panel vertices became one vertex of the garment
    g, offsets = t.sewn.garment, np.cumsum([0] + [len(x.uv_m) for x in t.sewn.meshes])
    from pipeline.pattern.sewing import pattern_stitches

    gaps_m = []
    for s in pattern_stitches(t.pattern, t.sewn.meshes):
        a = g.vertex_map[offsets[s.panel_a] + s.a]
        b = g.vertex_map[offsets[s.panel_b] + s.b]
        gaps_m.append(np.max(np.linalg.norm(g.vertices_m[a] - g.vertices_m[b], axis=1)))
    assert max(gaps_m) <= 1e-3
    # and the template's metrics (what bench.template_sewn reports per garment) say the same
    assert t.metrics["settled_max_stitch_gap_m"] == pytest.approx(max(gaps_m), abs=1e-6)
    # the garment's UVs are the pattern's own metres: the settled cloth is near its cut size
    ratio = _edge_ratio(t)
    assert 0.93 < np.median(ratio) < 1.07 and np.percentile(ratio, 99) < 1.35


def _mean_fold_deg(t) -> float:
    """Mean angle between neighbouring triangles' normals: a smooth drape bends gently, a pleat folds sharply."""
    import trimesh

    return float(np.degrees(trimesh.Trimesh(t.vertices, t.faces, process=False).face_adjacency_angles).mean())


def test_pleats_fold_the_skirt_the_plain_skirt_stays_smooth(body):
    _, pleated = _sew("a red denim mini skirt with pleats", body)
    _, plain = _sew("a red denim pencil mini skirt", body)
    assert pleated.metrics["design"]["pleats"] >= 4 and plain.metrics["design"]["pleats"] == 0
    pleated_hem = next(o for o in pleated.openings if o.label == "hem").perimeter_m
    plain_hem = next(o for o in plain.openings if o.label == "hem").perimeter_m
    assert pleated_hem > plain_hem + 0.15, "the pleats' fabric is in the hem"
    assert _mean_fold_deg(pleated) > 1.2 * _mean_fold_deg(plain), (_mean_fold_deg(pleated), _mean_fold_deg(plain))


def test_the_template_stage_writes_the_sewn_garment_and_its_pattern(tmp_path, body):
    from pipeline.pattern.export import PATTERN_FILES
    from pipeline.stage import JobParams, StageContext
    from pipeline.template.io import read_template_ply
    from pipeline.template.stage import run_template

    spec = parse_prompt("a red denim mini skirt with pleats")
    (tmp_path / "spec.json").write_text(spec.to_json())
    ctx = StageContext(tmp_path, JobParams(prompt=spec.prompt, seed=0, preset="draft"), "template")
    result = run_template(ctx)
    assert set(PATTERN_FILES) | {"template.ply", "template.openings.json", "template.panels.npz"} <= set(result.files)
    assert result.metrics["method"] == "pattern" and result.metrics["kind"] == "pleated skirt"
    vertices, faces = read_template_ply(tmp_path / "template.ply")
    panels = np.load(tmp_path / "template.panels.npz")
    assert len(panels["panel_id"]) == len(vertices) and panels["face_uv_m"].shape == (len(faces), 3, 2)
    assert panels["face_panel"].shape == (len(faces),) and set(panels["face_panel"]) == set(range(len(panels["panel_names"])))
    # each corner's pattern coordinates belong to that corner of template.ply's face: every edge keeps its cut length
    tri, uv = vertices[faces], panels["face_uv_m"]
    l3 = np.linalg.norm(tri - np.roll(tri, -1, axis=1), axis=2)
    l2 = np.linalg.norm(uv - np.roll(uv, -1, axis=1), axis=2)
    # (with the corners' coordinates wound the other way a third of a Triangle mesh's edges are off by > 15%)
    assert np.mean(np.abs(l3 / l2 - 1.0) > 0.15) < 0.1, np.mean(np.abs(l3 / l2 - 1.0) > 0.15)
    doc = json.loads((tmp_path / "pattern.json").read_text())
    assert set(doc["pattern"]["panels"]) == set(str(n) for n in panels["panel_names"])
    openings = json.loads((tmp_path / "template.openings.json").read_text())
    assert sorted(o["label"] for o in openings["openings"]) == ["hem", "waist"]


def test_a_sewn_garment_is_cut_for_the_body_the_job_names(tmp_path, body):
    """Made to measure: a pencil skirt for a heavier anny shape is cut to that body's waist, sewn on it without
    crossing it, and template.body.json tells the drape and the preview which body that was."""
    from pipeline.body import load_body
    from pipeline.body.shape import BodyShape
    from pipeline.stage import JobParams, StageContext
    from pipeline.template.io import BODY_NAME, read_made_for, read_template_ply
    from pipeline.template.stage import run_template

    shape = {"weight": 0.9, "gender": 0.3}
    heavier = load_body(BodyShape.from_dict(shape))
    assert heavier.measurements.waist_girth_m > 1.08 * body.measurements.waist_girth_m, "needs a body that differs"
    spec = parse_prompt("a tight black pencil skirt")
    (tmp_path / "spec.json").write_text(spec.to_json())
    ctx = StageContext(tmp_path, JobParams(prompt=spec.prompt, seed=0, preset="draft", options={"body": shape}),
                       "template")
    result = run_template(ctx)
    assert result.metrics["method"] == "pattern" and BODY_NAME in result.files
    assert read_made_for(tmp_path / BODY_NAME) == BodyShape.from_dict(shape)
    openings = json.loads((tmp_path / "template.openings.json").read_text())["openings"]
    waist_m = next(o["perimeter_m"] for o in openings if o["label"] == "waist")
    # a fitted waist sits on the body it was cut for with a little ease; on the reference body it would hang loose
    assert 1.0 <= waist_m / heavier.measurements.waist_girth_m <= 1.12, waist_m
    assert waist_m / body.measurements.waist_girth_m > 1.12, waist_m
    vertices, faces = read_template_ply(tmp_path / "template.ply")
    assert not cloth_crosses(vertices, faces, heavier.vertices, heavier.faces)


def test_the_template_stage_cuts_the_design_spec_json_keeps(tmp_path, body):
    """The parse stage's design is what gets sewn: a pleated skirt's spec.json edited to a pencil skirt's design is
    sewn as a pencil skirt (no pleats, its kind in the metrics and pattern.json), though the prompt says pleats."""
    from pipeline.parse.stage import run_parse
    from pipeline.stage import JobParams, StageContext
    from pipeline.template.stage import run_template

    params = JobParams(prompt="a red denim mini skirt with pleats", seed=0, preset="draft")
    run_parse(StageContext(tmp_path, params, "parse"))
    data = json.loads((tmp_path / "spec.json").read_text())
    assert (data["design"]["kind"], data["design"]["skirt"]) == ("pleated skirt", "pleated")
    data["design"].update(kind="pencil skirt", skirt="straight", pleats=0, flare=-0.02)
    (tmp_path / "spec.json").write_text(json.dumps(data))
    result = run_template(StageContext(tmp_path, params, "template"))
    assert result.metrics["method"] == "pattern" and result.metrics["kind"] == "pencil skirt"
    assert result.metrics["design"]["pleats"] == 0
    doc = json.loads((tmp_path / "pattern.json").read_text())
    assert doc["garmentdreamer"]["kind"] == "pencil skirt" and not doc["garmentdreamer"]["folds"]
    # the pleated cut's front has an edge per pleat's fold lines; the pencil skirt's is a plain outline
    assert len(doc["pattern"]["panels"]["skirt_front"]["edges"]) < 10
