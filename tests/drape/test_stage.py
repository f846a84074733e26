"""The drape stage through the runner, on the sewn pleated mini skirt: GLBs written, metrics all-zero crossings."""

import json

import pytest

from pipeline.drape import stage as drape_stage
from pipeline.drape.drape import DrapeConfig
from pipeline.registry import get_stage, plan
from pipeline.runner import run_one_stage
from pipeline.stage import JobParams
from pipeline.template.io import write_template_ply
from tests.sewn_garments import sewn_garment

SKIRT = "a red denim mini skirt with pleats"


def test_plan_adds_drape_when_asked_or_when_the_preset_includes_it():
    assert "drape" not in [s.name for s in plan(None)]
    assert "drape" not in [s.name for s in plan(None, {}, "draft")]
    assert "drape" in [s.name for s in plan(None, {}, "standard")]
    assert "drape" not in [s.name for s in plan(None, {"drape": False}, "standard")]
    assert "drape" in [s.name for s in plan(None, {"drape": True})]
    assert "drape" in [s.name for s in plan(None, {"drape": "true"})]
    assert "drape" not in [s.name for s in plan(None, {"drape": "false"})]


def test_stage_drapes_a_template_skirt(tmp_path, monkeypatch):
    template = sewn_garment(SKIRT)
    write_template_ply(tmp_path / "template.ply", template.vertices, template.faces)
    (tmp_path / "spec.json").write_text(json.dumps({"material": "denim"}))
    # the stage's own defaults (24 fps, half a second of settle) are for real jobs; keep CI short
    small = DrapeConfig(fps=12.0, settle_s=0.25)
    monkeypatch.setattr(drape_stage, "DrapeConfig", lambda: small)
    params = JobParams(prompt="a mini skirt", options={"drape": True, "motion": "turn", "seconds": 0.25})
    result = run_one_stage(get_stage("drape"), tmp_path, params)
    assert set(result.files) == {"draped.glb", "animation.glb", "metrics.json"}
    metrics = json.loads((tmp_path / "metrics.json").read_text())["drape"]
    assert metrics["frames"] == 4 and metrics["garment_vertices"] == len(template.vertices)
    assert metrics["fabric"] == "denim"  # the prompt's material reaches the cloth
    assert all(f["garment_body_intersections"] == 0 and f["garment_self_intersections"] == 0 for f in metrics["per_frame"])
    assert metrics["min_distance_m"] > 0
    assert (tmp_path / "animation.glb").stat().st_size > (tmp_path / "draped.glb").stat().st_size


def test_stage_refuses_a_bad_motion_before_any_work(tmp_path):
    params = JobParams(prompt="x", options={"drape": True, "motion": "moonwalk"})
    with pytest.raises(Exception) as err:
        run_one_stage(get_stage("drape"), tmp_path, params)
    assert getattr(err.value, "field", None) == "motion"


def test_stage_drapes_a_made_to_measure_garment_on_the_body_it_was_cut_for(tmp_path, monkeypatch):
    """template.body.json names the body the pattern was cut for: the drape starts from that body (no carrying
    the garment over from the reference body), and a job that names another body carries it from there."""
    from pipeline.body.shape import BodyShape
    from pipeline.template.io import BODY_NAME

    template = sewn_garment(SKIRT)
    write_template_ply(tmp_path / "template.ply", template.vertices, template.faces)
    cut_for = {"gender": 0.5, "age": 0.5, "muscle": 0.5, "weight": 0.9, "height": 0.5, "proportions": 0.5}
    (tmp_path / BODY_NAME).write_text(json.dumps({"shape": cut_for}))
    seen = []

    def capture(vertices, faces, request, config, progress=None, face_stretch_scale=None, face_bend_scale=None):
        seen.append(request)
        raise RuntimeError("captured")

    monkeypatch.setattr(drape_stage, "drape_garment", capture)
    for options in ({"drape": True, "body": {"weight": 0.9}}, {"drape": True, "body": {"height": 0.8}}, {"drape": True}):
        with pytest.raises(RuntimeError, match="captured"):
            run_one_stage(get_stage("drape"), tmp_path, JobParams(prompt="a mini skirt", options=options))
    made_for = BodyShape.from_dict(cut_for)
    assert [r.made_for for r in seen] == [made_for] * 3
    assert seen[0].shape == made_for, "the body it was cut for: nothing to carry over"
    assert seen[1].shape == BodyShape(height=0.8) and seen[2].shape is None
