"""No stage makes it worse, in the real chain: the splats stage fits Gaussians to the embedded guide's views and the
deformer fits the Gaussians' renders; on a pleated skirt, a shirt with a collar and placket and cargo trousers with
pockets, the mesh the deform stage hands on is nearer the guide's teacher surface than the template, by a margin
(the shirt), or the stage keeps the template where what it refused crossed the body or was worse by the teacher too
(see STRICT).

Before session 12 the stage's self-check judged its meshes on held-out Gaussian renders, whose depth leans to the
template the Gaussians started on, and it handed the template on (all three kinds here, at this budget; with the
draft's on the sewn templates, the skirt and the shirt at seed 0 and all three at seed 1); it now judges them on the
guide's own renders of the held-out cameras, and refuses an output whose held-out normal error rose.

Reduced budget: the sewn templates at the draft preset's budget (shared with test_teacher_gain.py through the sewing
cache), the splats stage at TEST_SPLATS (80 steps, 128 px views) and the deformer at TEST_DEFORM; BENCHMARKS.md
(Deformer, the real chain) has the draft preset's figures.
"""

from __future__ import annotations

from dataclasses import replace

import pytest

import pipeline.deform.stage as deform_stage
from pipeline import presets
from pipeline.registry import get_stage
from pipeline.runner import run_one_stage
from pipeline.stage import JobParams

from .teacher_scenes import TEACHER_PROMPTS as PROMPTS
from .teacher_scenes import write_job
DRAFT = presets.get_preset("draft")
TEST_SPLATS = replace(DRAFT.splats, iterations=80, init_points=12000, max_gaussians=14000, train_view_pool=24,
                      resolution_schedule_px=(128,), resolution_steps_at=(0.0,), output_size_px=128)
TEST_DEFORM = replace(DRAFT.deform, render_size_px=96, coarse_iterations=60, fine_iterations=60)
STRICT = ("shirt",)
"""Kinds whose handed-on mesh must gain on the template. On the sewn garments at this budget the other two keep the
template, each for a reason the teacher shares or a hard one: the cargo trousers' coarse mesh crosses the body after
its lift (1.975 -> 1.554 mm, 5.95 -> 5.62 deg; at 128 px it does not, and is handed on, 1.44 mm, but then the
shirt's, better by the teacher in both figures, is refused on a held-out normal error 0.14 deg higher); the pleated
skirt's meshes are 9-21% nearer in Chamfer at every budget tried but their normals 0.2-0.6 deg further off the
teacher's (the fit rounds the pleats' folds). Budgets tried: this one, 128 px, the draft deformer, the draft splats
(2.26 -> 1.79-2.06 mm, 13.10 -> 13.33-13.64 deg). On the distance-field templates this test first ran on, all three
gained."""
GAIN = 0.05
"""The handed-on mesh must be at least this share nearer the teacher (Chamfer) than the template; measured at this
budget against the smooth teacher on the distance-field templates, normal consistency from the start: skirt 10.0%, shirt 16.4%, trousers 19.0%, each
with its normal angle lower than the template's too (faceted teacher, flat form: 8.6%, 12.8%, 12.0%)."""


def chain(folder, prompt: str, deform: presets.DeformConfig) -> dict:
    """The splats and deform stages of ``folder``'s job at the test budget; the deform stage's metrics."""
    patched = replace(DRAFT, splats=TEST_SPLATS, deform=deform)
    saved, presets.PRESETS["draft"] = presets.PRESETS["draft"], patched
    original = deform_stage.deform_config
    deform_stage.deform_config = lambda ctx: deform
    try:
        params = JobParams(prompt=prompt, seed=0, preset="draft")
        run_one_stage(get_stage("splats"), folder, params)
        return dict(run_one_stage(get_stage("deform"), folder, params).metrics)
    finally:
        deform_stage.deform_config = original
        presets.PRESETS["draft"] = saved


@pytest.fixture(scope="module", params=sorted(PROMPTS))
def deformed(request, tmp_path_factory):
    folder = tmp_path_factory.mktemp(request.param.replace(" ", "_"))
    write_job(folder, PROMPTS[request.param], teacher_views=False)
    return request.param, chain(folder, PROMPTS[request.param], TEST_DEFORM)


def test_the_handed_on_mesh_is_nearer_the_teacher_than_the_template(deformed):
    kind, metrics = deformed
    teacher, handed = metrics["teacher"], metrics["handed_on"]
    assert metrics["self_check_views"] == "guide" and metrics["held_out_views"] == 4
    if kind in STRICT or not metrics["kept_input"]:
        assert not metrics["kept_input"] and handed in ("coarse", "fine"), (kind, handed, teacher)
        assert teacher["fine"] == teacher[handed]  # fine.ply is what was handed on
        assert teacher["fine"]["chamfer_mm"] < (1 - GAIN) * teacher["template"]["chamfer_mm"], (kind, handed, teacher)
        return
    # kept: each mesh it refused crossed the body, or was farther from the teacher, or had its normals further off
    # than the template's
    start, checked = teacher["template"], metrics["self_check"]
    for name, judged in (("coarse", "coarse"), ("fine_fitted", "fine")):
        refused = teacher[name]
        assert (checked[judged]["crosses"] or refused["chamfer_mm"] >= start["chamfer_mm"]
                or refused["normal_angle_deg"] > start["normal_angle_deg"]), (kind, name, teacher, checked)


def test_the_self_check_picks_between_coarse_and_fine_as_the_teacher_would(deformed):
    """The one of coarse and fine the self-check did not hand on is no nearer the teacher (to 0.05 mm) than the one
    it did."""
    kind, metrics = deformed
    teacher, handed = metrics["teacher"], metrics["handed_on"]
    if handed == "template":  # kept (the test above checks why): fine.ply is the template as it came in
        assert teacher["fine"] == teacher["template"], (kind, teacher)
        return
    other = teacher["fine_fitted"] if handed == "coarse" else teacher["coarse"]
    assert other["chamfer_mm"] >= teacher[handed]["chamfer_mm"] - 0.05, (kind, handed, teacher)
