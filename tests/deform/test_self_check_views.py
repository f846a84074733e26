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
