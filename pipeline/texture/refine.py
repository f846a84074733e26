"""VSD refinement of the NeTF (paper §3.4): renders of the textured mesh scored by the diffusion guidance.

Runs only when the job's guidance is ``diffusion`` (a local Stable Diffusion folder); the embedded guide has no
image prior to refine against, so the reconstruction alone stands. Each step renders the field on the mesh
from a random view, adds the VSD loss (frozen UNet vs its LoRA copy, which trains in ``after_backward``) to the
reconstruction loss on a pixel batch, so the texture sharpens without leaving the Gaussian renders.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
import torch

from pipeline.presets import Preset
from pipeline.render.cameras import orbit_cameras
from pipeline.texture.field import TextureField
from pipeline.texture.fit import PixelSamples, predicted_rgb, render_field
from pipeline.texture.views import Framing


def vsd_guidance_from_job(job_options: Mapping[str, Any], prompt: str, preset: Preset, seed: int):
    """The VSD guidance when the job asks for ``guidance=diffusion``, else None (embedded: no refinement)."""
    from pipeline.guidance.plugins import build_options, options_under

    name, raw = options_under(job_options, "guidance")
    if name != "diffusion":
        return None
    import dataclasses

    from pipeline.guidance.diffusion.loading import load_stable_diffusion, resolve_device
    from pipeline.guidance.diffusion.sds import DiffusionOptions
    from pipeline.guidance.diffusion.vsd import VariationalScoreDistillation

    options = build_options(DiffusionOptions, raw, "guidance.")
    pipe = load_stable_diffusion(options.model_dir, device=resolve_device(options.device, "guidance.device"))
    config = preset.vsd
    if options.guidance_scale is not None:
        config = dataclasses.replace(config, guidance_scale=float(options.guidance_scale))
    return VariationalScoreDistillation(pipe, options.prompt or prompt, config, seed=seed)


def refine_with_vsd(
    field: TextureField, verts_m: torch.Tensor, faces: torch.Tensor, samples: PixelSamples, guidance: Any,
    framing: Framing, iterations: int, render_px: int, lr_hash: float, lr_mlp: float, pixels_per_step: int,
    seed: int = 0, on_step: Callable[[int], None] | None = None,
) -> list[dict[str, float]]:
    """``iterations`` steps of VSD + reconstruction on the field; returns each step's loss terms."""
    optimizer = torch.optim.Adam([
        {"params": field.hash_parameters(), "lr": lr_hash},
        {"params": field.mlp.parameters(), "lr": lr_mlp},
    ], betas=(0.9, 0.99), eps=1e-15)
    rng = np.random.default_rng(seed)
    gen = torch.Generator().manual_seed(int(seed))
    batch = min(pixels_per_step, len(samples))
    log = []
    for step in range(iterations):
        elev = float(np.degrees(np.arcsin(rng.uniform(np.sin(np.radians(-30.0)), np.sin(np.radians(50.0))))))
        cams = orbit_cameras(elev, rng.uniform(0.0, 360.0), framing.distance_m, framing.fov_deg, render_px,
                             framing.target)
        image = render_field(field, verts_m, faces, cams, guidance.background_rgb)
        vsd = guidance.image_loss(image.permute(0, 3, 1, 2), step / max(iterations, 1))
        pick = torch.randint(0, len(samples), (batch,), generator=gen)
        recon = torch.nn.functional.mse_loss(predicted_rgb(field, samples, pick), samples.rgb[pick])
        optimizer.zero_grad(set_to_none=True)
        (vsd.total + recon).backward()
        optimizer.step()
        guidance.after_backward()
        log.append({**vsd.terms, "reconstruction": float(recon.detach())})
        if on_step is not None:
            on_step(step)
    return log
