"""``GET /v1/choices``: what a job may ask for (presets, the stages ``options.until`` may name), for forms and SDKs."""

from __future__ import annotations

from fastapi import APIRouter
from pydantic import BaseModel, Field

from pipeline.presets import DEFAULT_PRESET, PRESETS
from pipeline.registry import STOPPABLE_STAGES

router = APIRouter(prefix="/v1", tags=["choices"])


class Choices(BaseModel):
    presets: list[str] = Field(description="values for ``preset``, fastest first")
    default_preset: str
    until_stages: list[str] = Field(description="values for ``options.until``, in pipeline order")


@router.get("/choices", response_model=Choices)
def job_choices() -> Choices:
    """The presets and stopping stages this server knows, so a client offers only what it will accept."""
    return Choices(presets=list(PRESETS), default_preset=DEFAULT_PRESET, until_stages=list(STOPPABLE_STAGES))
