"""Request and response bodies of API v1 (Create / Public pairs)."""

from __future__ import annotations

import datetime as dt
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, StrictInt, StrictStr, field_validator

from pipeline.errors import InvalidInput
from pipeline.presets import get_preset
from pipeline.registry import STOPPABLE_STAGES
from pipeline.stage import MAX_SEED

JobState = Literal["queued", "running", "succeeded", "failed", "canceled"]


DrapeMotion = Literal["rest", "arms_raised", "walk", "turn", "pose"]
"""The drape stage's motions (pipeline/drape/motion.py MOTIONS; a test keeps the two equal)."""


class BodyShapeOptions(BaseModel):
    """anny phenotype of the body a garment is draped on: each in [0, 1], 0.5 = the average adult."""

    model_config = ConfigDict(extra="forbid")

    gender: float | None = Field(None, ge=0.0, le=1.0, description="0 female, 1 male")
    age: float | None = Field(None, ge=0.0, le=1.0)
    muscle: float | None = Field(None, ge=0.0, le=1.0)
    weight: float | None = Field(None, ge=0.0, le=1.0)
    height: float | None = Field(None, ge=0.0, le=1.0)
    proportions: float | None = Field(None, ge=0.0, le=1.0)


class JobOptions(BaseModel):
    """Options of a job; an unknown key is refused."""

    model_config = ConfigDict(extra="forbid")

    until: str | None = Field(None, description=f"last stage to run (exports follow): {', '.join(STOPPABLE_STAGES)}")
    guidance: Literal["embedded", "diffusion"] | None = Field(
        None, description="embedded (default, no weights) or diffusion (Stable Diffusion from the server's model folder)"
    )
    normals: Literal["embedded", "marigold"] | None = Field(
        None, description="normal estimator: embedded (default) or marigold (from the server's model folder)"
    )
    drape: bool | None = Field(None, description="also drape the garment on a body and play a motion (drape stage)")
    motion: DrapeMotion | None = Field(None, description="drape motion (default walk)")
    body: BodyShapeOptions | None = Field(None, description="body shape to drape on (default: the reference body)")
    pose: dict[str, tuple[float, float, float]] | None = Field(
        None, description="with motion 'pose': {anny bone: [rx, ry, rz] degrees}"
    )
    tightness: float | None = Field(None, ge=0.8, le=1.2, description="scales the garment's rest shape")
    seconds: float | None = Field(None, ge=0.05, le=10.0, description="length of the motion")
    fps: float | None = Field(None, ge=1.0, le=30.0, description="frames per second of the animation")

    @field_validator("until")
    @classmethod
    def _known_stage(cls, value: str | None) -> str | None:
        if value is not None and value not in STOPPABLE_STAGES:
            raise ValueError(f"unknown stage {value!r}; expected one of {', '.join(STOPPABLE_STAGES)}")
        return value


class JobCreate(BaseModel):
    """``POST /v1/jobs``: what garment to make."""

    model_config = ConfigDict(extra="forbid")

    prompt: StrictStr = Field(description='e.g. "a red denim mini skirt with pleats"')
    seed: StrictInt | None = Field(None, ge=0, le=MAX_SEED, description="same seed, same garment (default 0)")
    preset: StrictStr | None = Field(None, description="draft | standard | high (default draft)")
    options: JobOptions = Field(default_factory=JobOptions)

    @field_validator("prompt")
    @classmethod
    def _not_blank(cls, value: str) -> str:
        if not value.strip():
            raise ValueError("expected a description of the garment, got empty text")
        return value.strip()

    @field_validator("preset")
    @classmethod
    def _known_preset(cls, value: str | None) -> str | None:
        if value is not None:
            try:
                get_preset(value)
            except InvalidInput as exc:
                raise ValueError(exc.message.removeprefix("preset: ")) from None
        return value


class JobError(BaseModel):
    code: str
    message: str | None
    stage: str | None


class StagePublic(BaseModel):
    name: str
    state: str
    queue: str
    attempts: int
    seconds: float | None


class WaitingPublic(BaseModel):
    """The job's next stage is queued: where it stands on its queue (the fair order of ``worker.schedule``)."""

    stage: str = Field(description="the stage that waits")
    queue: str
    position: int = Field(description="1 = the next to start on its queue")
    ahead: int = Field(description="tasks before it: the stages running on its queue and those queued first")
    eta_s: float = Field(description="estimated seconds until it starts, from recorded stage times per preset")


class JobPublic(BaseModel):
    """A job as its owner sees it."""

    id: str
    state: JobState
    stage: str | None = Field(description="the stage running now (or next, or the last one)")
    progress: float = Field(description="overall, 0..1")
    stage_progress: float = Field(description="within the current stage, 0..1")
    queue_position: int | None = Field(description="1 = next to start; whenever the job's next stage is queued")
    waiting: WaitingPublic | None = Field(None, description="set while the job's next stage waits in its queue")
    error: JobError | None
    prompt: str
    seed: int
    preset: str
    options: dict[str, Any]
    stages: list[StagePublic]
    created_at: dt.datetime
    updated_at: dt.datetime
    started_at: dt.datetime | None
    finished_at: dt.datetime | None


class JobPage(BaseModel):
    items: list[JobPublic]
    next_cursor: str | None = Field(description="pass as ?cursor= for the next (older) page; null at the end")


class ArtifactPublic(BaseModel):
    name: str = Field(description="<stage>/<file>; GET /v1/jobs/{id}/artifacts/{name}")
    stage: str
    file: str
    size_bytes: int
    sha256: str
    content_type: str
    preview: bool
    created_at: dt.datetime
    url: str


class ArtifactList(BaseModel):
    items: list[ArtifactPublic]


class ErrorDetail(BaseModel):
    code: str
    message: str
    field: str | None = None


class ErrorBody(BaseModel):
    error: ErrorDetail
