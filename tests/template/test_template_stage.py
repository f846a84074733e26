"""The template stage through its contract: spec.json in, template.ply + template.openings.json + metrics out."""

import json

import numpy as np
import pytest
from template_cases import make_spec

from pipeline.errors import InvalidInput
from pipeline.geometry import boundary_loops
from pipeline.stage import JobParams, StageContext
from pipeline.template.io import read_template_ply
from pipeline.template.stage import run_template


def run_in(folder, spec_json: str, seed: int = 3, events=None):
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "spec.json").write_text(spec_json, encoding="utf-8")
    ctx = StageContext(
        workdir=folder,
        params=JobParams(prompt="x", seed=seed, preset="draft"),
        stage_name="template",
        on_event=events.append if events is not None else None,
    )
    return run_template(ctx)


@pytest.fixture(scope="module")
def skirt_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("skirt")
    events = []
    result = run_in(folder, make_spec("skirt", length="knee").to_json(), events=events)
    return folder, result, events


def test_files_read_back_with_the_loops_the_json_names(skirt_run):
    folder, result, _ = skirt_run
    assert set(result.files) == {"template.ply", "template.openings.json", "template.body.json"}
    vertices, faces = read_template_ply(folder / "template.ply")
    doc = json.loads((folder / "template.openings.json").read_text())
    assert doc["category"] == "skirt"
    assert [o["label"] for o in doc["openings"]] == ["waist", "hem"]
    loops_in_file = sorted(tuple(sorted(l)) for l in boundary_loops(faces))
    assert sorted(tuple(sorted(o["loop"])) for o in doc["openings"]) == loops_in_file
    for o in doc["openings"]:
        ring = vertices[o["loop"]]
        # loops are ordered: consecutive vertices are neighbours on the boundary
        assert np.linalg.norm(ring - np.roll(ring, -1, 0), axis=1).max() < 0.06
        assert o["perimeter_m"] == pytest.approx(np.linalg.norm(ring - np.roll(ring, -1, 0), axis=1).sum(), rel=1e-5)
        np.testing.assert_allclose(o["center_m"], ring.mean(axis=0), atol=1e-5)
    waist, hem = doc["openings"]
    assert waist["center_m"][1] > hem["center_m"][1] + 0.3


def test_metrics_report_the_checks(skirt_run):
    folder, result, events = skirt_run
    m = result.metrics
    vertices, faces = read_template_ply(folder / "template.ply")
    assert m["opening_count"] == 2 and m["opening_labels"] == ["waist", "hem"]
    assert m["manifold_with_boundary"] is True
    assert m["min_angle_deg"] >= 20 and m["edge_length_cv"] <= 0.35
    assert m["self_intersections"] == 0 and m["degenerate_faces"] == 0
    assert m["min_body_clearance_m"] >= 0.003
    assert m["vertex_count"] == len(vertices) and m["face_count"] == len(faces)
    json.dumps(m)  # lands in metrics.json as is
    fractions = [e["progress"] for e in events if e["type"] == "progress"]
    assert fractions == sorted(fractions) and fractions[-1] == 1.0


def test_same_seed_same_bytes(skirt_run, tmp_path):
    folder, _, _ = skirt_run
    run_in(tmp_path / "again", make_spec("skirt", length="knee").to_json())
    assert (tmp_path / "again" / "template.ply").read_bytes() == (folder / "template.ply").read_bytes()
    assert (tmp_path / "again" / "template.openings.json").read_bytes() == (
        folder / "template.openings.json"
    ).read_bytes()


@pytest.mark.parametrize("text", ["not json", json.dumps({"category": "skirt"})])
def test_broken_spec_is_refused_naming_the_spec(tmp_path, text):
    with pytest.raises(InvalidInput) as err:
        run_in(tmp_path, text)
    assert err.value.field == "spec"


def test_unknown_category_is_refused_naming_the_field(tmp_path):
    data = make_spec("skirt").to_dict()
    data["category"] = "hat"
    with pytest.raises(InvalidInput) as err:
        run_in(tmp_path, json.dumps(data))
    assert err.value.field == "category"
