"""Guidance plug-ins by name: ``embedded`` (default, no weights), ``diffusion`` (SDS, local model folder) and
``capture`` (the user's own 3D Gaussian splat of a real garment).

Job options select and configure one: ``guidance=diffusion``, ``guidance.model_dir=/models/sd21``; the capture's
options are ``capture.up``, ``capture.scale`` ... (pipeline.guidance.capture.guide.CaptureOptions).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from pipeline.guidance.base import Guidance, GuidanceScene
from pipeline.guidance.plugins import PluginRegistry, options_for, options_under
from pipeline.presets import Preset

DEFAULT_GUIDANCE = "embedded"

GUIDANCE: PluginRegistry[Guidance] = PluginRegistry(
    "guidance",
    {
        "embedded": "pipeline.guidance.embedded.guide:PLUGIN",
        "diffusion": "pipeline.guidance.diffusion.sds:PLUGIN",
        "capture": "pipeline.guidance.capture.guide:PLUGIN",
    },
)


def diffusion_device(job_options: Mapping[str, Any]) -> str | None:
    """The device a job's diffusion guidance runs on (its ``guidance.device``, ``auto`` resolved), or None when the
    job's guidance is not ``diffusion``."""
    name, options = options_under(job_options, "guidance")
    if name != "diffusion":
        return None
    from pipeline.guidance.diffusion.loading import resolve_device  # torch: only when diffusion is asked for

    return resolve_device(GUIDANCE.parse_options(name, options).device, "guidance.device")


def preset_for_guidance(job_options: Mapping[str, Any], preset: Preset) -> Preset:
    """``preset`` as a stage runs it under the job's guidance: with the diffusion budget for the device the model
    runs on when the guidance is ``diffusion`` (``Preset.for_diffusion``), else unchanged."""
    device = diffusion_device(job_options)
    return preset if device is None else preset.for_diffusion(device)


def guidance_from_job(job_options: Mapping[str, Any], scene: GuidanceScene, preset: Preset) -> Guidance:
    """The guidance a job's options choose (``embedded`` when none), built for ``scene``."""
    name, _ = options_under(job_options, "guidance")
    name = name or DEFAULT_GUIDANCE
    return GUIDANCE.create(name, options_for(GUIDANCE, name, job_options), scene=scene, preset=preset)
