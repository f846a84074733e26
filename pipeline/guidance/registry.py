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


def guidance_from_job(job_options: Mapping[str, Any], scene: GuidanceScene, preset: Preset) -> Guidance:
    """The guidance a job's options choose (``embedded`` when none), built for ``scene``."""
    name, _ = options_under(job_options, "guidance")
    name = name or DEFAULT_GUIDANCE
    return GUIDANCE.create(name, options_for(GUIDANCE, name, job_options), scene=scene, preset=preset)
