"""Normal estimators by name: ``embedded`` (default) and ``marigold``; job options ``normals=...``,
``normals.model_dir=...``."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from pipeline.guidance.plugins import PluginRegistry, options_under
from pipeline.normals.base import NormalEstimator

DEFAULT_NORMALS = "embedded"

NORMALS: PluginRegistry[NormalEstimator] = PluginRegistry(
    "normals",
    {"embedded": "pipeline.normals.embedded:PLUGIN", "marigold": "pipeline.normals.marigold:PLUGIN"},
)


def normals_from_job(job_options: Mapping[str, Any]) -> NormalEstimator:
    """The estimator a job's options choose (``embedded`` when none)."""
    name, options = options_under(job_options, "normals")
    return NORMALS.create(name or DEFAULT_NORMALS, options)
