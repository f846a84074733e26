"""No stage makes it worse, scored against the teacher: on a pleated skirt, a shirt with a collar and placket and
cargo trousers with pockets, the mesh the deformer hands on is nearer the embedded guide's teacher surface than the
template it started from, by a margin, and the stage does not keep the template (on GAINS; elsewhere it may keep
it, where what it refused was worse in Chamfer or normal angle, REFUSAL_THE_TEACHER_DOES_NOT_SHARE naming where
not; the real chain, Gaussians between guide and deformer: test_real_chain_gain.py).

The views are the teacher's own renders (perfect Gaussians); the template is the product's sewn one at the draft
preset's budget (the same garments as test_real_chain_gain.py, sewn once for both through the sewing cache); the
deformer runs at TEST_DEFORM, a reduced draft budget.
"""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

import pipeline.deform.stage as deform_stage
from pipeline.presets import get_preset
from pipeline.stage import JobParams, StageContext

from .teacher_scenes import TEACHER_PROMPTS, write_job

DETAILS = {"pleated skirt": ("pleats",), "shirt": ("collar", "buttons"), "cargo trousers": ("pockets",)}
TEST_DEFORM = replace(get_preset("draft").deform, coarse_iterations=60, fine_iterations=60)
GAIN = 0.05
"""The handed-on mesh is at least this share nearer the teacher (Chamfer) than the template..."""
GAINS = ("shirt",)
"""...on these kinds, where the stage must not keep its input (the sewn shirt at this budget hands on a mesh nearer
the teacher; the skirt's coarse mesh, which it refuses, is nearer with its normals further off). On the distance-
field templates this test first ran on, the trousers gained too (2.55 -> 1.79 mm)."""
REFUSAL_THE_TEACHER_DOES_NOT_SHARE = {
    "cargo trousers": "the self-check refuses the sewn trousers' coarse mesh (held-out error 7.95 against the "
                      "template's 7.18) that the teacher finds 5% nearer (1.975 -> 1.876 mm) with its normals "
                      "0.8 deg closer: the image-space judge is stricter than the surface here (issue 18, left)",
}
"""Kinds where the stage keeps its input although what it refused is better by the teacher: the check that the
teacher shares the refusal is an expected failure there, strict, so that it reports when the judge is mended."""
@pytest.fixture(scope="module", params=sorted(TEACHER_PROMPTS))
def deformed(request, tmp_path_factory):
    prompt, details = TEACHER_PROMPTS[request.param], DETAILS[request.param]
    folder = tmp_path_factory.mktemp(request.param.replace(" ", "_"))
    scene = write_job(folder, prompt)
    original = deform_stage.deform_config
    deform_stage.deform_config = lambda ctx: TEST_DEFORM
    try:
        result = deform_stage.run_deform(StageContext(workdir=folder, params=JobParams(prompt=prompt, seed=0)))
    finally:
        deform_stage.deform_config = original
    return request.param, scene, details, result.metrics


def test_the_spec_names_the_details_the_teacher_carries(deformed):
    _, scene, details, _ = deformed
    assert set(details) <= set(scene.spec.details)


def test_the_fine_mesh_gains_on_the_teacher_or_the_stage_keeps_its_input(deformed, request):
    kind, _, _, metrics = deformed
    teacher = metrics["teacher"]
    for name in ("template", "coarse", "fine"):
        assert teacher[name]["chamfer_mm"] > 0 and 0 < teacher[name]["normal_angle_deg"] < 90
    checked, handed = metrics["self_check"], metrics["handed_on"]
    assert set(checked) == {"template", "coarse", "fine"} and metrics["held_out_views"] == 4
    assert metrics["kept_input"] == (handed == "template")
    assert checked[handed]["error"] <= checked["template"]["error"]
    assert checked[handed]["depth_error_mm"] <= checked["template"]["depth_error_mm"]  # the views carry depth
    if handed != "fine":  # what the fit made is still scored, beside what was handed on
        assert teacher["fine"] == teacher[handed] and "fine_fitted" in teacher
    if kind in GAINS or not metrics["kept_input"]:
        assert not metrics["kept_input"], (kind, handed, teacher)
        assert teacher["fine"]["chamfer_mm"] < (1 - GAIN) * teacher["template"]["chamfer_mm"], (kind, handed, teacher)
        return
    # Kept: each mesh it refused was farther from the teacher or had its normals further off than the template's
    # (at this budget the skirt's coarse mesh is nearer with its normals further off).
    if kind in REFUSAL_THE_TEACHER_DOES_NOT_SHARE:
        request.applymarker(pytest.mark.xfail(strict=True, reason=REFUSAL_THE_TEACHER_DOES_NOT_SHARE[kind]))
    start = teacher["template"]
    for name in ("coarse", "fine_fitted"):
        refused = teacher[name]
        assert (refused["chamfer_mm"] >= start["chamfer_mm"]
                or refused["normal_angle_deg"] > start["normal_angle_deg"]), (kind, name, teacher)


def test_the_template_is_millimetres_off_the_teacher(deformed):
    """The relief is real geometry: the template misses it by millimetres, not by nothing nor by centimetres."""
    teacher = deformed[3]["teacher"]
    assert 0.5 < teacher["template"]["chamfer_mm"] < 8.0
    assert json.dumps(teacher)  # plain numbers for metrics.json
    assert np.isfinite([v for fig in teacher.values() for v in fig.values()]).all()
