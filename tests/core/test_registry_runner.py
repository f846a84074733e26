"""The stage plan, the runner's metrics merge and JobParams validation (no heavy stages run here)."""

import json

import pytest

from pipeline.errors import InvalidInput, MissingArtifact
from pipeline.registry import STAGES, STOPPABLE_STAGES, get_stage, plan
from pipeline.runner import merge_metrics, run_one_stage
from pipeline.stage import MAX_SEED, JobParams


def test_plan_until_template_stops_there_then_runs_final_stages():
    names = [s.name for s in plan("template")]
    finals = [s.name for s in STAGES if s.final]
    assert names[:2] == ["parse", "template"]
    assert names[2:] == finals
    assert "template" in STOPPABLE_STAGES and "parse" not in STOPPABLE_STAGES


def test_plan_without_until_runs_every_non_optional_stage_in_order():
    names = [s.name for s in plan(None)]
    order = [s.name for s in STAGES]
    assert names == sorted(names, key=order.index)
    assert names[0] == "parse" and names[-1] == [s.name for s in STAGES if s.final][-1]


def test_plan_refuses_unknown_stage_naming_the_field():
    with pytest.raises(InvalidInput) as err:
        plan("polish")
    assert err.value.field == "until" and "template" in err.value.message


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"prompt": 3}, "prompt"),
        ({"prompt": "a skirt", "seed": -1}, "seed"),
        ({"prompt": "a skirt", "seed": MAX_SEED + 1}, "seed"),
        ({"prompt": "a skirt", "seed": True}, "seed"),
        ({"prompt": "a skirt", "preset": "ultra"}, "preset"),
    ],
)
def test_job_params_refuse_bad_input_naming_the_field(kwargs, field):
    with pytest.raises(InvalidInput) as err:
        JobParams(**kwargs)
    assert err.value.field == field


def test_job_params_round_trip():
    params = JobParams(prompt="a red tee", seed=7, preset="standard", options={"until": "template"})
    assert JobParams.from_dict(json.loads(json.dumps(params.to_dict()))) == params


def test_merge_metrics_keeps_earlier_stages(tmp_path):
    merge_metrics(tmp_path, "parse", {"category": "skirt"}, 0.01)
    merge_metrics(tmp_path, "template", {"vertex_count": 3000}, 0.5)
    merged = json.loads((tmp_path / "metrics.json").read_text())
    assert merged["parse"] == {"category": "skirt"}
    assert merged["template"] == {"vertex_count": 3000}
    assert merged["seconds"] == {"parse": 0.01, "template": 0.5}


def test_run_one_stage_refuses_missing_inputs(tmp_path):
    with pytest.raises(MissingArtifact, match="spec.json"):
        run_one_stage(get_stage("template"), tmp_path, JobParams(prompt="a skirt"))
