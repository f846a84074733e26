"""spec.json keeps the design: the parse stage fills it for the job's seed and body, merges its notes into the
spec's, and the template stage reads it back (checked, each bad field named), or builds it for an older spec.json."""

from __future__ import annotations

import json

import pytest

from pipeline.body.shape import BodyShape
from pipeline.errors import InvalidInput
from pipeline.parse.parser import parse_prompt
from pipeline.parse.stage import run_parse
from pipeline.pattern.design import COLLAR_STYLES, GarmentDesign, design_from_spec
from pipeline.stage import JobParams, StageContext
from pipeline.template.stage import read_spec_and_design

# a top, a skirt whose design notes what it leaves out, trousers, a jumpsuit whose straps are noted and a belted coat
PROMPTS = ("a white button-down oxford shirt", "a red circle mini skirt with pleats", "olive cargo shorts",
           "a strapless black jumpsuit", "a beige trench coat with a belt")


def _parse(tmp_path, prompt: str, seed: int = 0, options: dict | None = None) -> tuple[StageContext, dict]:
    ctx = StageContext(workdir=tmp_path, params=JobParams(prompt=prompt, seed=seed, options=options or {}),
                       stage_name="parse")
    run_parse(ctx)
    return ctx, json.loads((tmp_path / "spec.json").read_text(encoding="utf-8"))


@pytest.mark.parametrize("prompt", PROMPTS)
def test_spec_json_keeps_the_design_and_the_template_stage_reads_it_back(tmp_path, prompt):
    ctx, data = _parse(tmp_path, prompt, seed=3)
    expected = design_from_spec(parse_prompt(prompt), 3)
    written = dict(data["design"])
    assert written.pop("seed") == 3
    assert written.pop("body") == {"shape": BodyShape().to_dict(), "reference": True}
    assert written == expected.to_dict()
    # every note the design makes is in spec.json's notes, after the parser's own
    assert data["notes"] == list(dict.fromkeys([*parse_prompt(prompt).notes, *expected.notes]))
    spec, design = read_spec_and_design(StageContext(tmp_path, ctx.params, "template"))
    assert design == expected and spec.notes == tuple(data["notes"])


def test_the_design_notes_reach_spec_json_notes(tmp_path):
    _, data = _parse(tmp_path, "a red circle mini skirt with pleats")
    assert "pleats: a circle skirt is sewn without pleats" in data["notes"]
    _, data = _parse(tmp_path, "a strapless black jumpsuit")
    assert any(note.startswith("strapless: a jumpsuit is sewn with straps") for note in data["notes"])


def test_the_design_names_the_body_the_job_cuts_it_for(tmp_path):
    shape = {"weight": 0.9, "gender": 0.3}
    ctx, data = _parse(tmp_path, "a tight black pencil skirt", options={"body": shape})
    assert data["design"]["body"] == {"shape": BodyShape.from_dict(shape).to_dict(), "reference": False}
    assert read_spec_and_design(ctx)[1].kind == "pencil skirt"
    # the same spec.json read by a job for the reference body is another job's design
    other = StageContext(tmp_path, JobParams(prompt=ctx.params.prompt), "template")
    with pytest.raises(InvalidInput) as info:
        read_spec_and_design(other)
    assert info.value.field == "spec.design.body"


def test_a_design_drawn_for_another_seed_is_refused(tmp_path):
    ctx, _ = _parse(tmp_path, "a navy hoodie", seed=1)
    with pytest.raises(InvalidInput) as info:
        read_spec_and_design(StageContext(tmp_path, JobParams(prompt=ctx.params.prompt, seed=2), "template"))
    assert info.value.field == "spec.design.seed" and "seed 1" in info.value.message


def test_an_older_spec_json_without_a_design_gets_one_built(tmp_path):
    spec = parse_prompt("a navy hoodie")
    (tmp_path / "spec.json").write_text(spec.to_json(), encoding="utf-8")
    read, design = read_spec_and_design(StageContext(tmp_path, JobParams(prompt=spec.prompt), "template"))
    assert read == spec and design is None


@pytest.mark.parametrize(("change", "field"), [
    (lambda d: d.update(collar="cape"), "spec.design.collar"),
    (lambda d: d.update(pleats=-2), "spec.design.pleats"),
    (lambda d: d.update(hood="yes"), "spec.design.hood"),
    (lambda d: d.update(belt=1), "spec.design.belt"),
    (lambda d: d.update(ease_m=True), "spec.design.ease_m"),
    (lambda d: d.update(notes="none"), "spec.design.notes"),
    (lambda d: d.pop("sleeve"), "spec.design.sleeve"),
    (lambda d: d.update(sheen=0.3), "spec.design"),
    (lambda d: d.update(category="skirt"), "spec.design.category"),
    (lambda d: d["body"]["shape"].update(weight=1.5), "spec.design.body.shape.weight"),
    (lambda d: d.update(body="reference"), "spec.design.body"),
    (lambda d: d.pop("seed"), "spec.design.seed"),
])
def test_a_malformed_design_is_a_clear_error_naming_the_field(tmp_path, change, field):
    ctx, data = _parse(tmp_path, "a navy hoodie")
    change(data["design"])
    (tmp_path / "spec.json").write_text(json.dumps(data), encoding="utf-8")
    with pytest.raises(InvalidInput) as info:
        read_spec_and_design(ctx)
    assert info.value.field == field, info.value.message


def test_a_design_reads_back_from_its_own_json():
    for prompt in PROMPTS:
        design = design_from_spec(parse_prompt(prompt), 4)
        assert GarmentDesign.from_dict(json.loads(json.dumps(design.to_dict()))) == design


def test_the_collar_vocabulary_is_the_library_s():
    from pipeline.pattern.library.collars import COLLARS

    assert set(COLLAR_STYLES) == {"none", *COLLARS}
