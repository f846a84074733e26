"""Guidance plug-ins by name: ``embedded`` (default, no weights) and ``diffusion`` (SDS, local model folder).

Job options select and configure one: ``guidance=diffusion``, ``guidance.model_dir=/models/sd21``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from pipeline.guidance.base import Guidance, GuidanceScene
from pipeline.guidance.plugins import PluginRegistry, options_under
from pipeline.presets import Preset

DEFAULT_GUIDANCE = "embedded"

GUIDANCE: PluginRegistry[Guidance] = PluginRegistry(
    "guidance",
    {
        "embedded": "pipeline.guidance.embedded.guide:PLUGIN",
        "diffusion": "pipeline.guidance.diffusion.sds:PLUGIN",
    },
)


def guidance_from_job(job_options: Mapping[str, Any], scene: GuidanceScene, preset: Preset) -> Guidance:
    """The guidance a job's options choose (``embedded`` when none), built for ``scene``."""
    name, options = options_under(job_options, "guidance")
    return GUIDANCE.create(name or DEFAULT_GUIDANCE, options, scene=scene, preset=preset)
