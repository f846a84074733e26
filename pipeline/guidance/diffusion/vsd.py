"""Variational score distillation (ProlificDreamer; paper §3.4 texture refinement) with a LoRA UNet.

The frozen model's guided score is compared with the score of a LoRA-adapted copy of the same UNet that keeps
learning the distribution of the current renders: grad = w(t) (eps_pretrained - eps_lora). The LoRA weights train
on the renders with the ordinary denoising loss. Both UNets are one module: the adapter is switched off for the
frozen branch, so memory holds one UNet.
"""

from __future__ import annotations

from typing import Any

import torch
import torch.nn.functional as F

from pipeline.errors import OptionalDependencyMissing
from pipeline.guidance.base import Guidance, GuidanceLoss, RenderedViews
from pipeline.guidance.diffusion import score
from pipeline.guidance.diffusion.prompts import conditional_and_unconditional, wrap_prompt
from pipeline.presets import VSDConfig

LORA_TARGETS = ("to_q", "to_k", "to_v", "to_out.0")
"""Attention projections the adapter is attached to (the usual LoRA targets for a diffusion UNet)."""


def add_lora(unet: Any, rank: int) -> list[torch.nn.Parameter]:
    """Attach a trainable LoRA adapter to ``unet``'s attention projections; returns its parameters."""
    try:
        from peft import LoraConfig
    except ImportError as exc:
        raise OptionalDependencyMissing(
            f"VSD needs peft (pip install 'garmentdreamer[diffusion]'): {exc}", field="guidance"
        ) from None
    unet.add_adapter(LoraConfig(r=rank, lora_alpha=rank, init_lora_weights="gaussian", target_modules=list(LORA_TARGETS)))
    params = [p for name, p in unet.named_parameters() if "lora_" in name]
    for p in params:
        p.requires_grad_(True)
    return params


class VariationalScoreDistillation(Guidance):
    """VSD for one prompt. Call ``after_backward()`` after each backward pass to step the LoRA weights."""

    background_rgb = (1.0, 1.0, 1.0)

    def __init__(self, pipe: Any, prompt: str, config: VSDConfig, seed: int = 0) -> None:
        self.pipe = pipe
        self.config = config
        self.text = wrap_prompt(prompt, config.prompt_prefix, config.prompt_suffix)
        self.cond, self.uncond = conditional_and_unconditional(pipe, self.text, "")
        self.size_px = score.model_size_px(pipe, None)
        self.predicts = score.prediction_type(pipe)
        self.num_timesteps = int(pipe.scheduler.config.num_train_timesteps)
        self.generator = torch.Generator(device="cpu").manual_seed(int(seed))
        self.lora_params = add_lora(pipe.unet, config.lora_rank)
        self.lora_optimizer = torch.optim.AdamW(self.lora_params, lr=config.lora_lr)

    def image_loss(self, images: torch.Tensor, step_fraction: float) -> GuidanceLoss:
        """VSD loss on ``[B, 3, H, W]`` images plus the LoRA's denoising loss (each reaches only its own weights)."""
        unet = self.pipe.unet
        latents = score.images_to_latents(self.pipe, images, self.size_px, self.generator)
        batch = latents.shape[0]
        abar = score.alphas_cumprod(self.pipe, latents.device)
        bounds = score.timestep_bounds(self.num_timesteps, self.config.t_range)
        t = score.sample_timesteps(batch, bounds, self.generator).to(latents.device)
        with torch.no_grad():
            noise = torch.randn(latents.shape, generator=self.generator).to(latents)
            noisy = self.pipe.scheduler.add_noise(latents, noise, t)
            unet.disable_adapters()
            eps_pretrained = score.guided_eps(
                unet, noisy, t, self.cond, self.uncond, self.config.guidance_scale, abar, self.predicts
            )
            unet.enable_adapters()
            eps_lora = score.predict_eps(unet, noisy, t, self.cond.expand(batch, -1, -1), abar, self.predicts)
            grad = score.sds_weight(abar[t]).view(-1, 1, 1, 1) * (eps_pretrained - eps_lora)
        vsd = score.distillation_loss(latents, grad).to(images.device)
        lora = self._lora_loss(latents.detach(), abar).to(images.device)
        return GuidanceLoss(
            total=vsd + lora,
            terms={"vsd": float(vsd.detach()), "lora": float(lora.detach()), "vsd_grad_norm": float(grad.norm())},
        )

    def _lora_loss(self, latents: torch.Tensor, abar: torch.Tensor) -> torch.Tensor:
        """Denoising loss that teaches the LoRA UNet the distribution of the current renders (any t)."""
        batch = latents.shape[0]
        t = torch.randint(0, self.num_timesteps, (batch,), generator=self.generator).to(latents.device)
        noise = torch.randn(latents.shape, generator=self.generator).to(latents)
        noisy = self.pipe.scheduler.add_noise(latents, noise, t)
        out = self.pipe.unet(noisy, t, encoder_hidden_states=self.cond.expand(batch, -1, -1)).sample
        if self.predicts == "v_prediction":
            a = abar[t].view(-1, 1, 1, 1)
            target = a.sqrt() * noise - (1.0 - a).sqrt() * latents
        else:
            target = noise
        return F.mse_loss(out.float(), target.float())

    def loss(self, views: RenderedViews, step_fraction: float) -> GuidanceLoss:
        return self.image_loss(views.rgb.permute(0, 3, 1, 2), step_fraction)

    def after_backward(self) -> None:
        """Step the LoRA weights on the gradients the last backward left, then clear them."""
        self.lora_optimizer.step()
        self.lora_optimizer.zero_grad(set_to_none=True)

    def metrics(self) -> dict[str, Any]:
        return {"kind": "vsd", "prompt": self.text, "guidance_scale": self.config.guidance_scale}
