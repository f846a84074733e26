"""``GET /v1/choices``: what a job may ask for (presets, stopping stages, plug-ins, motions), for forms and SDKs."""

from __future__ import annotations

from typing import get_args

from fastapi import APIRouter
from pydantic import BaseModel, Field

from api.deps import SettingsDep
from api.schemas import DrapeMotion, JobOptions
from pipeline.presets import DEFAULT_PRESET, PRESETS
from pipeline.registry import STOPPABLE_STAGES
from worker.sweep import offered_plugins

router = APIRouter(prefix="/v1", tags=["choices"])


class Choices(BaseModel):
    presets: list[str] = Field(description="values for ``preset``, fastest first")
    default_preset: str
    until_stages: list[str] = Field(description="values for ``options.until``, in pipeline order")
    guidance: list[str] = Field(description="values for ``options.guidance`` this deployment can run, the default first")
    normals: list[str] = Field(description="values for ``options.normals`` this deployment can run, the default first")
    motions: list[str] = Field(description="values for ``options.motion`` (with ``options.drape``)")


def literal_option_values(field: str) -> list[str]:
    """The values the ``Literal[...] | None`` option ``field`` of JobOptions accepts, in the order written there."""
    literal = next(arg for arg in get_args(JobOptions.model_fields[field].annotation) if arg is not type(None))
    return list(get_args(literal))


@router.get("/choices", response_model=Choices)
def job_choices(settings: SettingsDep) -> Choices:
    """The choices this server knows, so a client offers only what it will accept (model plug-ins only where a
    live worker has their model)."""
    offered = offered_plugins(settings)
    return Choices(
        presets=list(PRESETS),
        default_preset=DEFAULT_PRESET,
        until_stages=list(STOPPABLE_STAGES),
        guidance=[v for v in literal_option_values("guidance") if f"guidance:{v}" in offered],
        normals=[v for v in literal_option_values("normals") if f"normals:{v}" in offered],
        motions=list(get_args(DrapeMotion)),
    )
