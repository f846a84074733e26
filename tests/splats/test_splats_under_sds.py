"""SDS drives the Gaussians: real steps under a tiny random Stable Diffusion pipeline loaded from disk."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

pytest.importorskip("diffusers")

from garment_fixtures import skirt_scene  # noqa: E402
from tiny_diffusion_models import build_tiny_stable_diffusion  # noqa: E402
from pipeline.guidance.registry import guidance_from_job  # noqa: E402
from pipeline.presets import get_preset  # noqa: E402
from pipeline.splats.optimize import Framing, optimise  # noqa: E402
from pipeline.splats.stage import initial_gaussians  # noqa: E402


def test_sds_steps_move_the_gaussians(tmp_path):
    model_dir = build_tiny_stable_diffusion(tmp_path)
    scene = skirt_scene()
    preset = get_preset("draft")
    guide = guidance_from_job({"guidance": "diffusion", "guidance.model_dir": str(model_dir)}, scene, preset)
    config = dataclasses.replace(preset.splats, iterations=3, init_points=1500, train_view_pool=3,
                                 resolution_schedule_px=(32,), resolution_steps_at=(0.0,), opacity_reset_at=(),
                                 densify_from_to=(2.0, 2.0))
    gaussians = initial_gaussians(scene, guide, config, seed=0)
    start = gaussians.detached()
    grads = []
    original_after = guide.after_backward

    def record() -> None:
        grads.append(torch.cat([gaussians.means.grad.flatten(), gaussians.colors.grad.flatten()]))
        original_after()

    guide.after_backward = record
    optimise(gaussians, guide, config, Framing.of(np.asarray(scene.vertices_m), config.fov_deg), seed=0)
    assert len(grads) == 3
    for g in grads:
        assert torch.isfinite(g).all() and float(g.abs().max()) > 0
    assert float((gaussians.means - start.means).abs().max()) > 1e-6
    assert float((gaussians.colors - start.colors).abs().max()) > 1e-4
