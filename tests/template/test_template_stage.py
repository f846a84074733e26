"""The template stage through its contract: spec.json in, the sewn template.ply + template.openings.json + metrics
out; the same seed sews the same bytes (what the sewing cache relies on), and bad input is refused naming it."""

import json

import numpy as np
import pytest

from pipeline.errors import InvalidInput
from pipeline.geometry import boundary_loops
from pipeline.parse.parser import parse_prompt
from pipeline.stage import JobParams, StageContext
from pipeline.template.io import read_template_ply
from pipeline.template.stage import run_template

SKIRT = "a red denim mini skirt with pleats"
"""Sewn in tests/sewing and tests/drape too: one sew for all of them through the cache."""


def run_in(folder, spec_json: str, seed: int = 0, events=None, options=None):
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "spec.json").write_text(spec_json, encoding="utf-8")
    ctx = StageContext(
        workdir=folder,
        params=JobParams(prompt="x", seed=seed, preset="draft", options=options or {}),
        stage_name="template",
        on_event=events.append if events is not None else None,
    )
    return run_template(ctx)


@pytest.fixture(scope="module")
def skirt_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("skirt")
    events = []
    result = run_in(folder, parse_prompt(SKIRT).to_json(), events=events)
    return folder, result, events


def test_files_read_back_with_the_loops_the_json_names(skirt_run):
    folder, result, _ = skirt_run
    assert {"template.ply", "template.openings.json", "template.body.json", "template.panels.npz",
            "pattern.json"} <= set(result.files)
    vertices, faces = read_template_ply(folder / "template.ply")
    doc = json.loads((folder / "template.openings.json").read_text())
    assert doc["category"] == "skirt"
    assert sorted(o["label"] for o in doc["openings"]) == ["hem", "waist"]
    loops_in_file = sorted(tuple(sorted(l)) for l in boundary_loops(faces))
    assert sorted(tuple(sorted(o["loop"])) for o in doc["openings"]) == loops_in_file
    for o in doc["openings"]:
        ring = vertices[o["loop"]]
        # loops are ordered: consecutive vertices are neighbours on the boundary
        assert np.linalg.norm(ring - np.roll(ring, -1, 0), axis=1).max() < 0.06
        assert o["perimeter_m"] == pytest.approx(np.linalg.norm(ring - np.roll(ring, -1, 0), axis=1).sum(), rel=1e-5)
        np.testing.assert_allclose(o["center_m"], ring.mean(axis=0), atol=1e-5)
    by_label = {o["label"]: o for o in doc["openings"]}
    assert by_label["waist"]["center_m"][1] > by_label["hem"]["center_m"][1] + 0.2


def test_metrics_report_the_checks(skirt_run):
    folder, result, events = skirt_run
    m = result.metrics
    vertices, faces = read_template_ply(folder / "template.ply")
    assert m["method"] == "pattern" and m["opening_count"] == 2
    assert m["manifold_with_boundary"] is True
    assert m["min_angle_deg"] >= 20
    assert m["self_intersections"] == 0 and m["degenerate_faces"] == 0
    assert m["vertex_count"] == len(vertices) <= 3000 and m["face_count"] == len(faces)
    json.dumps(m)  # lands in metrics.json as is
    fractions = [e["progress"] for e in events if e["type"] == "progress"]
    assert fractions == sorted(fractions) and fractions[-1] == 1.0


def test_the_same_seed_sews_the_same_bytes_afresh(skirt_run, tmp_path, monkeypatch):
    """The cache's premise: a garment sewn again, not taken from the cache, is byte for byte the one kept."""
    monkeypatch.setenv("GARMENTDREAMER_SEW_CACHE_ENTRIES", "0")
    folder, _, _ = skirt_run
    again = run_in(tmp_path / "again", parse_prompt(SKIRT).to_json())
    assert again.metrics["sewn_from_cache"] is False
    for name in ("template.ply", "template.openings.json", "pattern.json"):
        assert (tmp_path / "again" / name).read_bytes() == (folder / name).read_bytes(), name
    kept, sewn = np.load(folder / "template.panels.npz"), np.load(tmp_path / "again" / "template.panels.npz")
    assert sorted(kept.files) == sorted(sewn.files)
    for key in kept.files:  # (an .npz's own bytes carry the time it was written)
        np.testing.assert_array_equal(kept[key], sewn[key], err_msg=key)


def test_a_second_job_of_the_same_garment_takes_it_from_the_cache(skirt_run, tmp_path):
    folder, _, _ = skirt_run
    again = run_in(tmp_path / "again", parse_prompt(SKIRT).to_json())
    assert again.metrics["sewn_from_cache"] is True
    assert (tmp_path / "again" / "template.ply").read_bytes() == (folder / "template.ply").read_bytes()


@pytest.mark.parametrize("text", ["not json", json.dumps({"category": "skirt"})])
def test_broken_spec_is_refused_naming_the_spec(tmp_path, text):
    with pytest.raises(InvalidInput) as err:
        run_in(tmp_path, text)
    assert err.value.field == "spec"


def test_unknown_category_is_refused_naming_the_field(tmp_path):
    data = parse_prompt(SKIRT).to_dict()
    data["category"] = "hat"
    with pytest.raises(InvalidInput) as err:
        run_in(tmp_path, json.dumps(data))
    assert err.value.field == "category"


def test_the_distance_field_template_is_refused_by_name(tmp_path):
    """Jobs once chose ``options.template=field``; there is one way to make a template now, and a client still
    asking for the other hears so before any work."""
    with pytest.raises(InvalidInput) as err:
        run_in(tmp_path, parse_prompt(SKIRT).to_json(), options={"template": "field"})
    assert err.value.field == "options.template" and "distance-field" in err.value.message
    assert not (tmp_path / "template.ply").exists()
