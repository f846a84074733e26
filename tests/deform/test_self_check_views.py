"""What the deform stage's self-check judges by: the guide's own renders only where the guide can make them; a
guidance that cannot (diffusion, a capture) leaves the Gaussians' views as the judge, and a wrong setting is named."""

from __future__ import annotations

import pytest
import torch

from pipeline.deform.guidance import Guidance
from pipeline.deform.stage import judging_views
from pipeline.errors import InvalidInput
from pipeline.render.cameras import orbit_cameras
from pipeline.stage import JobParams, StageContext


def _views() -> Guidance:
    cams = orbit_cameras(0.0, 0.0, 1.2, 40.0, 16, target=(0.0, 0.7, 0.0))
    ones = torch.ones(1, 16, 16)
    return Guidance(cams, torch.rand(1, 16, 16, 3), ones, torch.zeros(1, 16, 16, 3), ones * 1.2)


@pytest.mark.parametrize("options", [{"guidance": "diffusion"}, {"guidance": "capture"}])
def test_a_guidance_without_reference_views_leaves_the_gaussians_as_the_judge(tmp_path, options):
    views = _views()
    ctx = StageContext(workdir=tmp_path, params=JobParams(prompt="a skirt", seed=0, options=options))
    judge, source = judging_views(ctx, views, "guide")
    assert source == "gaussians" and judge is views


def test_the_embedded_guide_without_its_inputs_leaves_the_gaussians_as_the_judge(tmp_path):
    views = _views()  # no spec.json / template.ply in the folder: the guide cannot be rebuilt
    judge, source = judging_views(StageContext(workdir=tmp_path, params=JobParams(prompt="a skirt")), views, "guide")
    assert source == "gaussians" and judge is views


def test_an_unknown_judge_is_refused_by_name(tmp_path):
    with pytest.raises(InvalidInput, match="deform.self_check_views"):
        judging_views(StageContext(workdir=tmp_path, params=JobParams(prompt="a skirt")), _views(), "teacher")


def _figures(iou: float, normal_deg: float) -> dict[str, float]:
    return {"mask_iou": iou, "normal_error_deg": normal_deg, "error": normal_deg + 90.0 * (1.0 - iou)}


def test_worse_normals_are_forgiven_only_for_a_silhouette_gain_ten_times_larger():
    from pipeline.deform.self_check import improves

    # the real chain's pleated skirt (seed 1): a silhouette tracing the pleats' envelope, 9% farther from the truth
    assert not improves(_figures(0.990, 10.7), _figures(0.981, 10.0))
    # the capture 12 cm longer than its template (the held-out figures of tests/guidance/test_capture.py)
    assert improves(_figures(0.7718, 11.876), _figures(0.6812, 11.528))
    assert improves(_figures(0.990, 9.9), _figures(0.981, 10.0))  # better everywhere
    assert not improves(_figures(0.60, 11.0), _figures(0.70, 10.0))  # worse everywhere


def test_a_mesh_that_crosses_itself_or_the_body_never_beats_one_that_does_not():
    from pipeline.deform.self_check import improves

    clean, better = _figures(0.981, 10.0), _figures(0.995, 8.0)
    assert improves(better, clean)
    assert not improves({**better, "crosses": True}, {**clean, "crosses": False})
    assert improves({**better, "crosses": True}, {**clean, "crosses": True})  # no worse than its input
    assert improves({**better, "crosses": False}, {**clean, "crosses": True})
