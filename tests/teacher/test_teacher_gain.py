"""No stage makes it worse, scored against the teacher: on a pleated skirt, a shirt with a collar and placket and
cargo trousers with pockets, the mesh the deformer hands on is nearer the embedded guide's teacher surface than the
template it started from, by a margin, and the stage does not keep the template; its normals are no further off the
teacher's than the template's (the pleated skirt's are: NORMALS_FURTHER_OFF). The real chain, Gaussians between
guide and deformer: test_real_chain_gain.py.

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
GAIN = 0.04
"""On every kind here the handed-on mesh is at least this share nearer the teacher (Chamfer) than the template, and
the stage does not keep its input (seed 0, this budget: trousers 1.975 -> 1.876 mm, skirt 2.259 -> 1.833, shirt
2.474 -> 2.269; the trousers' 5.0%, the least, is why not 0.05, which the platform's rounding could cross). Until
the self-check's mask IoU compared sampled coverages (thresholded at 0.5, the teacher's own surface scored 0.969
against its own views), it refused the trousers' coarse mesh and the skirt's."""
NORMALS_FURTHER_OFF = {
    "pleated skirt": "the fine mesh is 19% nearer the teacher (2.259 -> 1.833 mm) but its normals are further off "
                     "(13.10 -> 13.67 deg): the fit rounds the pleats' folds, and at 96 px the held-out views do not "
                     "show it (their normal error falls, 9.83 -> 9.66 deg; issue 18, left)",
}
"""Kinds whose handed-on normals are further off the teacher's than the template's: the check is an expected
failure there, strict, so that it reports when the fit keeps the folds."""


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


def test_the_handed_on_mesh_gains_on_the_teacher(deformed):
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
    assert not metrics["kept_input"], (kind, handed, teacher)
    assert teacher["fine"]["chamfer_mm"] < (1 - GAIN) * teacher["template"]["chamfer_mm"], (kind, handed, teacher)


def test_the_handed_on_normals_are_no_further_off_the_teacher(deformed, request):
    kind, _, _, metrics = deformed
    if kind in NORMALS_FURTHER_OFF:
        request.applymarker(pytest.mark.xfail(strict=True, reason=NORMALS_FURTHER_OFF[kind]))
    teacher = metrics["teacher"]
    assert teacher["fine"]["normal_angle_deg"] <= teacher["template"]["normal_angle_deg"], (kind, teacher)


def test_the_template_is_millimetres_off_the_teacher(deformed):
    """The relief is real geometry: the template misses it by millimetres, not by nothing nor by centimetres."""
    teacher = deformed[3]["teacher"]
    assert 0.5 < teacher["template"]["chamfer_mm"] < 8.0
    assert json.dumps(teacher)  # plain numbers for metrics.json
    assert np.isfinite([v for fig in teacher.values() for v in fig.values()]).all()
