"""Pieces SDS and VSD share: images to latents, timestep ranges, noise predictions, the w(t) weighting."""

from __future__ import annotations

from typing import Any

import torch
import torch.nn.functional as F


def model_size_px(pipe: Any, override_px: int | None) -> int:
    """Side of the images the model was trained on (UNet latent size x VAE downsampling), unless overridden."""
    if override_px:
        return int(override_px)
    return int(pipe.unet.config.sample_size) * int(pipe.vae_scale_factor)


def images_to_latents(pipe: Any, images: torch.Tensor, size_px: int, generator: torch.Generator) -> torch.Tensor:
    """``[B, 3, H, W]`` images in [0, 1] -> ``[B, C, h, w]`` scaled VAE latents, differentiable in the images."""
    if images.shape[-2:] != (size_px, size_px):
        images = F.interpolate(images, size=(size_px, size_px), mode="bilinear", align_corners=False)
    vae = pipe.vae
    x = images.to(device=vae.device, dtype=vae.dtype) * 2.0 - 1.0
    posterior = vae.encode(x).latent_dist
    return posterior.sample(generator=generator) * vae.config.scaling_factor


def timestep_bounds(num_train_timesteps: int, t_range: tuple[float, float]) -> tuple[int, int]:
    """Integer timestep interval ``[lo, hi]`` for a fractional range."""
    lo = int(round(t_range[0] * num_train_timesteps))
    hi = int(round(t_range[1] * num_train_timesteps))
    lo = min(max(lo, 0), num_train_timesteps - 1)
    hi = min(max(hi, lo), num_train_timesteps - 1)
    return lo, hi


def sample_timesteps(batch: int, bounds: tuple[int, int], generator: torch.Generator) -> torch.Tensor:
    """``[B]`` integer timesteps drawn uniformly in ``bounds`` (inclusive)."""
    return torch.randint(bounds[0], bounds[1] + 1, (batch,), generator=generator, dtype=torch.long)


def alphas_cumprod(pipe: Any, device: torch.device) -> torch.Tensor:
    """``[T]`` cumulative signal fraction of the model's noise schedule."""
    return pipe.scheduler.alphas_cumprod.to(device=device, dtype=torch.float32)


def sds_weight(abar_t: torch.Tensor) -> torch.Tensor:
    """w(t) = 1 - alpha_bar(t): the noise variance at t, the usual SDS weighting (DreamFusion)."""
    return 1.0 - abar_t


def prediction_type(pipe: Any) -> str:
    """What the UNet predicts (``epsilon`` or ``v_prediction``), as the scheduler config records it."""
    return str(getattr(pipe.scheduler.config, "prediction_type", "epsilon"))


def predict_eps(
    unet: Any,
    noisy_latents: torch.Tensor,
    t: torch.Tensor,
    text_emb: torch.Tensor,
    abar: torch.Tensor,
    predicts: str = "epsilon",
) -> torch.Tensor:
    """The UNet's noise estimate; a v-prediction model's output is converted to epsilon."""
    out = unet(noisy_latents, t, encoder_hidden_states=text_emb).sample
    if predicts == "v_prediction":
        a = abar[t].view(-1, 1, 1, 1)
        return a.sqrt() * out + (1.0 - a).sqrt() * noisy_latents
    return out


def guided_eps(
    unet: Any,
    noisy_latents: torch.Tensor,
    t: torch.Tensor,
    cond: torch.Tensor,
    uncond: torch.Tensor,
    scale: float,
    abar: torch.Tensor,
    predicts: str = "epsilon",
) -> torch.Tensor:
    """Classifier-free guided noise estimate: eps_u + scale * (eps_c - eps_u), both branches in one UNet call."""
    batch = noisy_latents.shape[0]
    emb = torch.cat([cond.expand(batch, -1, -1), uncond.expand(batch, -1, -1)])
    eps = predict_eps(unet, torch.cat([noisy_latents, noisy_latents]), torch.cat([t, t]), emb, abar, predicts)
    eps_cond, eps_uncond = eps.chunk(2)
    return eps_uncond + scale * (eps_cond - eps_uncond)


def distillation_loss(latents: torch.Tensor, grad: torch.Tensor) -> torch.Tensor:
    """A loss whose gradient in ``latents`` is exactly ``grad`` (the SDS/VSD trick: MSE to a detached target)."""
    grad = torch.nan_to_num(grad, nan=0.0, posinf=0.0, neginf=0.0)
    target = (latents - grad).detach()
    return 0.5 * F.mse_loss(latents, target, reduction="sum") / latents.shape[0]
