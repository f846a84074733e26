"""Marigold normals (diffusers' MarigoldNormalsPipeline) from a local model folder.

Marigold predicts camera-frame normals with x right, y up and z towards the viewer; they are turned into the
project's OpenCV camera frame (y down, z forward) and then into world space.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import torch
import torch.nn.functional as F

from pipeline.guidance.diffusion.loading import NORMALS_MODEL_DIR_ENV, load_pipeline, resolve_model_dir
from pipeline.guidance.plugins import Plugin
from pipeline.normals.base import NormalEstimator, NormalInputs, camera_to_world_normals, unit_or_zero

_MARIGOLD_TO_OPENCV = torch.tensor([1.0, -1.0, -1.0])


@dataclass(frozen=True)
class MarigoldOptions:
    model_dir: str | None = None
    """Local diffusers Marigold normals folder; default ``$GARMENTDREAMER_MARIGOLD_MODEL_DIR``."""
    steps: int = 4
    """Denoising steps per image (the LCM/turbo checkpoints need 1-4)."""
    ensemble: int = 1
    """Predictions averaged per image."""
    processing_px: int | None = None
    """Side the images are processed at; None = the model's default."""
    min_alpha: float = 0.5
    """Pixels the Gaussians cover less than this get no normal (Marigold also predicts the background)."""
    seed: int = 0
    device: str = "cpu"


class MarigoldNormals(NormalEstimator):
    """Normals predicted from the RGB views alone by a Marigold pipeline."""

    def __init__(self, pipe: Any, options: MarigoldOptions) -> None:
        self.pipe = pipe
        self.options = options

    @torch.no_grad()
    def predict_camera_normals(self, rgb: torch.Tensor) -> torch.Tensor:
        """``[B, H, W, 3]`` images -> ``[B, H, W, 3]`` unit normals in Marigold's camera frame."""
        kwargs: dict[str, Any] = {"num_inference_steps": self.options.steps, "ensemble_size": self.options.ensemble,
                                  "output_type": "pt",
                                  "generator": torch.Generator().manual_seed(self.options.seed)}
        if self.options.processing_px:
            kwargs["processing_resolution"] = self.options.processing_px
        out = self.pipe(rgb.permute(0, 3, 1, 2).clamp(0, 1), **kwargs).prediction  # [B, 3, H, W]
        if out.shape[-2:] != rgb.shape[1:3]:
            out = F.interpolate(out, size=rgb.shape[1:3], mode="bilinear", align_corners=False)
        return unit_or_zero(out.permute(0, 2, 3, 1).float())

    def estimate(self, inputs: NormalInputs) -> torch.Tensor:
        cam = self.predict_camera_normals(inputs.rgb) * _MARIGOLD_TO_OPENCV
        world = camera_to_world_normals(cam, inputs.cameras)
        seen = (inputs.alpha >= self.options.min_alpha)[..., None]
        return torch.where(seen, unit_or_zero(world), torch.zeros_like(world))


def load_marigold(options: MarigoldOptions) -> MarigoldNormals:
    path = resolve_model_dir(options.model_dir, "normals.model_dir", NORMALS_MODEL_DIR_ENV)
    return MarigoldNormals(load_pipeline("MarigoldNormalsPipeline", path, options.device), options)


def _factory(options: MarigoldOptions, **context: Any) -> MarigoldNormals:
    return load_marigold(options)


PLUGIN = Plugin("marigold", MarigoldOptions, _factory, "Marigold normals from a local diffusers folder")
