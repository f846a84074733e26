"""Score distillation sampling (DreamFusion; paper §3.2): the Gaussians' renders pulled towards the text prompt.

grad_theta L_SDS = E_{t, eps}[ w(t) (eps_hat(z_t; prompt, t) - eps) dz/dtheta ], with classifier-free guidance at
scale 100, t uniform in [0.02, 0.98] of the schedule, narrowed to [0.02, 0.55] part-way (reference code figures).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import torch

from pipeline.guidance.base import Guidance, GuidanceLoss, GuidanceScene, RenderedViews
from pipeline.guidance.diffusion import score
from pipeline.guidance.diffusion.loading import DEVICE_AUTO, load_stable_diffusion, resolve_device
from pipeline.guidance.diffusion.prompts import conditional_and_unconditional, wrap_prompt
from pipeline.guidance.plugins import Plugin
from pipeline.presets import SDSConfig


@dataclass(frozen=True)
class DiffusionOptions:
    """Job options of the ``diffusion`` guidance (``guidance.<name>=...``)."""

    model_dir: str | None = None
    """Local diffusers Stable Diffusion folder; default ``$GARMENTDREAMER_SD_MODEL_DIR``."""
    device: str = DEVICE_AUTO
    """Where the model runs: ``auto`` (CUDA when torch sees a GPU, else the CPU), ``cpu`` or ``cuda[:N]``. The
    preset's diffusion budget follows it (``Preset.diffusion_gpu`` / ``diffusion_cpu``)."""
    guidance_scale: float | None = None
    """Override of the preset's CFG scale (ref: 100)."""
    prompt: str | None = None
    """Text to distil instead of the spec's prompt."""


class ScoreDistillation(Guidance):
    """SDS under a frozen Stable Diffusion pipeline (``pipe``), for one prompt."""

    background_rgb = (1.0, 1.0, 1.0)

    def __init__(self, pipe: Any, prompt: str, config: SDSConfig, seed: int = 0) -> None:
        self.pipe = pipe
        self.device = str(pipe.vae.device)
        self.config = config
        self.text = wrap_prompt(prompt, config.prompt_prefix, config.prompt_suffix)
        self.cond, self.uncond = conditional_and_unconditional(pipe, self.text, config.negative_prompt)
        self.size_px = score.model_size_px(pipe, config.model_size_px)
        self.predicts = score.prediction_type(pipe)
        self.num_timesteps = int(pipe.scheduler.config.num_train_timesteps)
        self.generator = torch.Generator(device="cpu").manual_seed(int(seed))

    def timestep_range(self, step_fraction: float) -> tuple[int, int]:
        """Integer t interval at this point of training (wide first, narrowed after ``narrow_at_fraction``)."""
        frac = self.config.t_range if step_fraction < self.config.narrow_at_fraction else self.config.t_range_late
        return score.timestep_bounds(self.num_timesteps, frac)

    def image_loss(self, images: torch.Tensor, step_fraction: float) -> GuidanceLoss:
        """SDS loss for ``[B, 3, H, W]`` images in [0, 1]; its gradient in the latents is w(t)(eps_hat - eps)."""
        latents = score.images_to_latents(self.pipe, images, self.size_px, self.generator)
        batch = latents.shape[0]
        bounds = self.timestep_range(step_fraction)
        t = score.sample_timesteps(batch, bounds, self.generator).to(latents.device)
        abar = score.alphas_cumprod(self.pipe, latents.device)
        with torch.no_grad():
            noise = torch.randn(latents.shape, generator=self.generator).to(latents)
            noisy = self.pipe.scheduler.add_noise(latents, noise, t)
            eps_hat = score.guided_eps(
                self.pipe.unet, noisy, t, self.cond, self.uncond, self.config.guidance_scale, abar, self.predicts
            )
            grad = score.sds_weight(abar[t]).view(-1, 1, 1, 1) * (eps_hat - noise)
        # Back on the renders' device: the Gaussians may stay on the CPU while the model runs on a GPU.
        loss = score.distillation_loss(latents, grad).to(images.device)
        return GuidanceLoss(
            total=loss,
            terms={"sds": float(loss.detach()), "sds_grad_norm": float(grad.norm()), "t_mean": float(t.float().mean())},
        )

    def loss(self, views: RenderedViews, step_fraction: float) -> GuidanceLoss:
        return self.image_loss(views.rgb.permute(0, 3, 1, 2), step_fraction)

    def metrics(self) -> dict[str, Any]:
        return {"kind": "diffusion", "prompt": self.text, "guidance_scale": self.config.guidance_scale,
                "device": self.device, "model_size_px": self.size_px}


def _make_sds(options: DiffusionOptions, scene: GuidanceScene, config: SDSConfig) -> ScoreDistillation:
    pipe = load_stable_diffusion(options.model_dir, device=resolve_device(options.device, "guidance.device"))
    if options.guidance_scale is not None:
        config = dataclasses.replace(config, guidance_scale=float(options.guidance_scale))
    return ScoreDistillation(pipe, options.prompt or scene.spec.prompt, config, seed=scene.seed)


def _factory(options: DiffusionOptions, *, scene: GuidanceScene, preset: Any) -> ScoreDistillation:
    return _make_sds(options, scene, preset.sds)


PLUGIN = Plugin(
    name="diffusion",
    options_cls=DiffusionOptions,
    factory=_factory,
    summary="SDS under a Stable Diffusion model from a local folder (paper §3.2)",
)
