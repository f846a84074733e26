"""VSD refinement of the NeTF through the diffusion guidance, on a tiny random Stable Diffusion pipeline."""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

sys.path.insert(0, str(Path(__file__).parent.parent / "guidance"))

from texture_scenes import open_tube, ring_cameras  # noqa: E402
from tiny_diffusion_models import build_tiny_stable_diffusion  # noqa: E402

from pipeline import presets  # noqa: E402
from pipeline.stage import JobParams, StageContext  # noqa: E402
from pipeline.texture.field import TextureField  # noqa: E402
from pipeline.texture.fit import render_field  # noqa: E402
from pipeline.texture.refine import vsd_guidance_from_job  # noqa: E402
from pipeline.texture.stage import run_texture  # noqa: E402

pytest.importorskip("diffusers")
pytest.importorskip("peft")


@pytest.fixture(scope="module")
def tiny_sd(tmp_path_factory):
    return build_tiny_stable_diffusion(tmp_path_factory.mktemp("tiny_sd"))


def test_vsd_gradient_reaches_the_texture_field(tiny_sd):
    preset = presets.get_preset("draft")
    guidance = vsd_guidance_from_job({"guidance": "diffusion", "guidance.model_dir": str(tiny_sd)}, "a red skirt",
                                     preset, seed=0)
    vertices, faces, _ = open_tube()
    field = TextureField.around(vertices, preset.texture)
    image = render_field(field, torch.as_tensor(vertices, dtype=torch.float32), torch.as_tensor(faces),
                         ring_cameras(1, 32))
    guidance.image_loss(image.permute(0, 3, 1, 2), 0.5).total.backward()
    assert torch.isfinite(field.table.grad).all() and float(field.table.grad.abs().max()) > 0
    assert all(p.grad is not None and float(p.grad.abs().max()) > 0 for p in field.mlp.parameters())


def test_embedded_guidance_means_no_refinement():
    assert vsd_guidance_from_job({}, "a skirt", presets.get_preset("draft"), 0) is None
    assert vsd_guidance_from_job({"guidance": "embedded"}, "a skirt", presets.get_preset("draft"), 0) is None


def test_stage_refines_with_vsd_when_the_job_uses_diffusion(tmp_path, tiny_sd, monkeypatch):
    from texture_scenes import write_stage_inputs

    write_stage_inputs(tmp_path, size_px=32, n_views=8)
    draft = presets.PRESETS["draft"]
    quick = dataclasses.replace(draft.texture, iterations=10, texture_size_px=64, turntable_frames=2,
                                turntable_size_px=32)
    # The diffusion path runs the CPU budget's VSD steps (not the embedded schedule's fields): a quick one here.
    budget = dataclasses.replace(draft.diffusion_cpu, vsd_iterations=3, vsd_render_px=32)
    monkeypatch.setitem(presets.PRESETS, "draft", dataclasses.replace(draft, texture=quick, diffusion_cpu=budget))
    options = {"guidance": "diffusion", "guidance.model_dir": str(tiny_sd), "guidance.device": "cpu"}
    ctx = StageContext(workdir=tmp_path, params=JobParams(prompt="a red skirt", options=options),
                       stage_name="texture")
    metrics = run_texture(ctx).metrics
    assert metrics["vsd_steps"] == 3
    # The reconstruction term keeps the refined field on the Gaussian renders.
    assert np.isfinite(metrics["vsd_reconstruction_last"])
    assert metrics["vsd_reconstruction_last"] < metrics["fit_mse_first"]
