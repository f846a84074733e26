"""SDS and VSD run for real on a tiny random Stable Diffusion pipeline saved to disk and loaded back offline."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

pytest.importorskip("diffusers")

from pipeline.errors import InvalidInput  # noqa: E402
from pipeline.guidance.diffusion import score  # noqa: E402
from pipeline.guidance.diffusion.loading import load_stable_diffusion  # noqa: E402
from pipeline.guidance.diffusion.prompts import wrap_prompt  # noqa: E402
from pipeline.guidance.diffusion.sds import ScoreDistillation  # noqa: E402
from pipeline.guidance.diffusion.vsd import VariationalScoreDistillation  # noqa: E402
from pipeline.guidance.base import GuidanceScene  # noqa: E402
from pipeline.guidance.registry import guidance_from_job  # noqa: E402
from pipeline.parse.spec import GarmentSpec, NamedColor  # noqa: E402
from pipeline.presets import SDSConfig, VSDConfig, get_preset  # noqa: E402


def _spec() -> GarmentSpec:
    return GarmentSpec(
        prompt="A red denim skirt.", category="skirt", colors=(NamedColor("red", (0.8, 0.1, 0.1)),),
        material="denim", pattern="solid", details=(), sleeve_length="none", length="knee", fit="regular",
    )


@pytest.fixture(scope="module")
def pipe(tiny_sd_dir):
    return load_stable_diffusion(str(tiny_sd_dir))


def test_missing_or_wrong_model_folder_names_the_option(tmp_path, monkeypatch):
    monkeypatch.delenv("GARMENTDREAMER_SD_MODEL_DIR", raising=False)
    with pytest.raises(InvalidInput) as err:
        load_stable_diffusion(None)
    assert err.value.field == "guidance.model_dir"
    with pytest.raises(InvalidInput, match="model_index.json"):
        load_stable_diffusion(str(tmp_path))


def test_loaded_pipeline_is_frozen(pipe):
    assert not any(p.requires_grad for p in pipe.unet.parameters())
    assert not any(p.requires_grad for p in pipe.vae.parameters())


def test_prompt_wrapper():
    assert wrap_prompt("A red denim skirt.", "A DSLR photo of ", ", white background") == (
        "A DSLR photo of a red denim skirt, white background"
    )


def test_timestep_range_narrows_part_way(pipe):
    sds = ScoreDistillation(pipe, "a red skirt", SDSConfig())
    assert sds.timestep_range(0.1) == (20, 980)
    assert sds.timestep_range(0.9) == (20, 550)
    t = score.sample_timesteps(4000, sds.timestep_range(0.9), torch.Generator().manual_seed(0))
    assert int(t.min()) >= 20 and int(t.max()) <= 550 and int(t.max()) > 500


def test_distillation_loss_gradient_is_the_given_gradient():
    latents = torch.randn(2, 4, 3, 3, requires_grad=True)
    grad = torch.randn(2, 4, 3, 3)
    score.distillation_loss(latents, grad).backward()
    # Per-sample mean over the batch: d/dlatents = grad / B.
    assert torch.allclose(latents.grad, grad / 2, atol=1e-6)


def test_sds_steps_give_finite_nonzero_gradients_and_move_the_parameters(pipe):
    sds = ScoreDistillation(pipe, "a red denim skirt", SDSConfig(), seed=3)
    images = torch.full((2, 3, 24, 24), 0.5).requires_grad_(True)  # resized to the model's 32 px inside
    start = images.detach().clone()
    optimizer = torch.optim.Adam([images], lr=1e-2)
    for step in range(3):
        optimizer.zero_grad()
        out = sds.image_loss(images, step / 3)
        out.total.backward()
        assert torch.isfinite(images.grad).all()
        assert float(images.grad.abs().max()) > 0.0
        assert math.isfinite(out.terms["sds"]) and out.terms["sds_grad_norm"] > 0
        optimizer.step()
    assert float((images.detach() - start).abs().max()) > 1e-3


def test_guidance_scale_changes_the_gradient(pipe):
    images = torch.rand(1, 3, 32, 32, generator=torch.Generator().manual_seed(1))
    grads = []
    for scale in (1.0, 100.0):
        sds = ScoreDistillation(pipe, "a red skirt", SDSConfig(guidance_scale=scale), seed=5)
        x = images.clone().requires_grad_(True)
        sds.image_loss(x, 0.0).total.backward()
        grads.append(x.grad)
    assert not torch.allclose(grads[0], grads[1])


def test_diffusion_guidance_is_built_from_job_options(tiny_sd_dir):
    scene = GuidanceScene(spec=_spec(), vertices_m=np.zeros((3, 3)), faces=np.array([[0, 1, 2]]))
    guide = guidance_from_job(
        {"guidance": "diffusion", "guidance.model_dir": str(tiny_sd_dir), "guidance.guidance_scale": "50"},
        scene, get_preset("draft"),
    )
    assert isinstance(guide, ScoreDistillation)
    assert guide.config.guidance_scale == 50.0
    assert guide.text.startswith("A DSLR photo of a red denim skirt")
    with pytest.raises(InvalidInput) as err:
        guidance_from_job({"guidance": "diffusion", "guidance.modeldir": "x"}, scene, get_preset("draft"))
    assert err.value.field == "guidance.modeldir"


def test_vsd_moves_images_and_trains_its_lora(tiny_sd_dir):
    pipe = load_stable_diffusion(str(tiny_sd_dir))  # own copy: the adapter is attached in place
    vsd = VariationalScoreDistillation(pipe, "a red skirt", VSDConfig(), seed=2)
    lora_before = [p.detach().clone() for p in vsd.lora_params]
    assert lora_before, "no LoRA parameters attached"
    images = torch.rand(2, 3, 32, 32, generator=torch.Generator().manual_seed(0)).requires_grad_(True)
    out = vsd.image_loss(images, 0.5)
    out.total.backward()
    assert torch.isfinite(images.grad).all() and float(images.grad.abs().max()) > 0
    vsd.after_backward()
    moved = max(float((p.detach() - b).abs().max()) for p, b in zip(vsd.lora_params, lora_before))
    assert moved > 0
    frozen = [p for n, p in pipe.unet.named_parameters() if "lora_" not in n]
    assert not any(p.requires_grad for p in frozen)
