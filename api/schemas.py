"""Request and response bodies of API v1 (Create / Public pairs)."""

from __future__ import annotations

import datetime as dt
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, StrictInt, StrictStr, StringConstraints, field_validator

from pipeline.body.bones import ANNY_BONES
from pipeline.cloth.fabrics import FABRICS
from pipeline.drape.options import FPS_RANGE, MAX_BONE_NAME_CHARS, SECONDS_RANGE, TIGHTNESS_RANGE
from pipeline.errors import InvalidInput
from pipeline.presets import get_preset
from pipeline.registry import STOPPABLE_STAGES
from pipeline.stage import MAX_SEED
from pipeline.template.stage import refuse_template_option

JobState = Literal["queued", "running", "succeeded", "failed", "canceled", "deleted", "expired"]
"""``deleted`` (``DELETE /v1/jobs/{id}``) and ``expired`` (older than the retention): the record is kept, its
artifacts are gone (their downloads answer 410)."""


DrapeMotion = Literal["rest", "arms_raised", "walk", "turn", "pose"]
"""The drape stage's motions (pipeline/drape/motion.py MOTIONS; a test keeps the two equal)."""


BoneName = Annotated[str, StringConstraints(min_length=1, max_length=MAX_BONE_NAME_CHARS)]
"""An anny bone (pipeline/body/bones.py); unknown names are refused at submit by pipeline.drape.options."""
Rotation = tuple[float, float, float]
"""[rx, ry, rz] degrees, each within ±180 (checked at submit by pipeline.drape.motion.parse_pose)."""


class BodyShapeOptions(BaseModel):
    """anny phenotype of the body a garment is draped on: each in [0, 1], 0.5 = the average adult."""

    # NaN / Infinity are refused everywhere: SQLite would store them, PostgreSQL's JSON would not (a 500)
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)

    gender: float | None = Field(None, ge=0.0, le=1.0, description="0 female, 1 male")
    age: float | None = Field(None, ge=0.0, le=1.0)
    muscle: float | None = Field(None, ge=0.0, le=1.0)
    weight: float | None = Field(None, ge=0.0, le=1.0)
    height: float | None = Field(None, ge=0.0, le=1.0)
    proportions: float | None = Field(None, ge=0.0, le=1.0)


class JobOptions(BaseModel):
    """Options of a job; an unknown key is refused, and the drape options are checked as the drape stage reads them
    (``pipeline.drape.options``) at submit, so a bad bone fails now rather than minutes later."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, populate_by_name=True)

    until: str | None = Field(None, description=f"last stage to run (exports follow): {', '.join(STOPPABLE_STAGES)}",
                              json_schema_extra={"enum": [*STOPPABLE_STAGES, None]})
    guidance: Literal["embedded", "diffusion", "capture"] | None = Field(
        None, description="embedded (default, no weights), diffusion (Stable Diffusion from the server's model folder) "
        "or capture (the user's own 3D Gaussian splat, uploaded with POST /v1/jobs/capture)"
    )
    capture: StrictStr | None = Field(
        None, max_length=40, description="set by the server to the stored capture's file name on POST /v1/jobs/capture "
        "(never a path; a JSON submit cannot name one)")
    capture_up: StrictStr | None = Field(
        None, alias="capture.up", max_length=80,
        description="the capture's up axis in its own frame: +x, -x, +y, -y, +z, -z or 'x,y,z' (default: estimated)")
    capture_scale: float | None = Field(None, alias="capture.scale", gt=0,
                                        description="metres per capture unit (default: estimated to fit the body)")
    capture_offset_m: StrictStr | None = Field(
        None, alias="capture.offset_m", max_length=80, description="'x,y,z' metres added to the aligned capture")
    capture_anchor: Literal["top", "whole"] | None = Field(
        None, alias="capture.anchor", description="top (scale and place from the waist / shoulders) or whole")
    capture_min_opacity: float | None = Field(None, alias="capture.min_opacity", ge=0.0, lt=1.0,
                                              description="Gaussians fainter than this are dropped as floaters")
    normals: Literal["embedded", "marigold"] | None = Field(
        None, description="normal estimator: embedded (default) or marigold (from the server's model folder)"
    )
    drape: bool | None = Field(None, description="also drape the garment on a body and play a motion (drape stage)")
    motion: DrapeMotion | None = Field(None, description="drape motion (default walk)")
    body: BodyShapeOptions | None = Field(None, description="body shape to drape on (default: the reference body)")
    pose: dict[BoneName, Rotation] | None = Field(
        None, max_length=len(ANNY_BONES), description="with motion 'pose': {anny bone: [rx, ry, rz] degrees}",
        examples=[{"upperarm01.L": [0, -40, 0], "upperarm01.R": [0, 40, 0]}],
    )
    tightness: float | None = Field(None, ge=TIGHTNESS_RANGE[0], le=TIGHTNESS_RANGE[1],
                                    description="scales the garment's rest shape")
    seconds: float | None = Field(None, ge=SECONDS_RANGE[0], le=SECONDS_RANGE[1], description="length of the motion")
    fps: float | None = Field(None, ge=FPS_RANGE[0], le=FPS_RANGE[1],
                              description="frames per second of the animation (default 24)")
    template: StrictStr | None = Field(
        None, description="'pattern', the only way a template is made (cut from a sewing pattern for the body, sewn "
        "and settled on the cloth engine); 'field', the distance-field template of earlier versions, is refused")
    fabric: str | None = Field(None, description="cloth to simulate (default: the material the prompt names)",
                               json_schema_extra={"enum": [*FABRICS, None]})

    @field_validator("template")
    @classmethod
    def _sewn_template(cls, value: str | None) -> str | None:
        try:
            refuse_template_option({"template": value})
        except InvalidInput as exc:
            raise ValueError(exc.message.removeprefix("options.template: ")) from None
        return value

    @field_validator("until")
    @classmethod
    def _known_stage(cls, value: str | None) -> str | None:
        if value is not None and value not in STOPPABLE_STAGES:
            raise ValueError(f"unknown stage {value!r}; expected one of {', '.join(STOPPABLE_STAGES)}")
        return value


class JobCreate(BaseModel):
    """``POST /v1/jobs``: what garment to make."""

    model_config = ConfigDict(extra="forbid", json_schema_extra={"examples": [
        {"prompt": "a red denim mini skirt with pleats", "seed": 1},
        {"prompt": "a navy hoodie", "preset": "standard", "options": {"until": "texture", "guidance": "embedded"}},
        {"prompt": "a white linen shirt", "options": {"drape": True, "motion": "arms_raised", "body": {"height": 0.7},
                                                        "fabric": "denim"}},
        {"prompt": "a black maxi dress", "options": {"drape": True, "motion": "pose",
                                                       "pose": {"upperarm01.L": [0, -40, 0]}}},
    ]})

    prompt: StrictStr = Field(description='e.g. "a red denim mini skirt with pleats"')
    seed: StrictInt | None = Field(None, ge=0, le=MAX_SEED, description="same seed, same garment (default 0)")
    preset: StrictStr | None = Field(None, description="draft | standard | high (default draft)")
    options: JobOptions = Field(default_factory=JobOptions)
    callback_url: StrictStr | None = Field(
        None, max_length=2000, description="http(s) URL that gets the job's end POSTed (job.succeeded / job.failed "
        "/ job.canceled), signed with the key's webhook secret; public addresses only unless the server allows others",
        examples=["https://example.com/hooks/garmentdreamer"])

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


class OutputPublic(BaseModel):
    """One main output of an ended job (``worker.outputs``): a file a user downloads."""

    model_config = ConfigDict(json_schema_extra={"examples": [
        {"name": "export/garment.glb", "kind": "glb", "url": "/v1/jobs/9f2c.../artifacts/export/garment.glb",
         "size": 482113, "sha256": "5e1f...", "expires_at": None}]})

    name: str = Field(description="<stage>/<file>, as in /v1/jobs/{id}/artifacts")
    kind: str = Field(description="glb, obj_zip (OBJ + MTL + textures), obj, obj_material, obj_texture, "
                                  "obj_normal_map, preview, gaussians, gaussians_spz, draped_glb, animation_glb, "
                                  "pattern_json, pattern_svg, pattern_dxf, pattern_pdf (the sewing pattern)")
    url: str = Field(description="where to download it: a presigned S3 URL (S3 store), or this API's own download "
                                 "path (local store; send the API key)")
    size: int = Field(description="bytes")
    sha256: str
    expires_at: dt.datetime | None = Field(description="when the presigned URL stops working (read the job again "
                                                       "for a fresh one); null: the API's own URL, no expiry")


class WebhookDeliveryPublic(BaseModel):
    """One POST of the job's webhook."""

    event: str = Field(description="job.succeeded, job.failed or job.canceled")
    attempt: int
    status_code: int | None = Field(description="the receiver's answer; null: none (refused, unreachable, timeout) "
                                                "or the POST is still in flight (sent false)")
    error: str | None
    delivered: bool = Field(description="a 2xx answer: no further attempt")
    sent: bool = Field(True, description="the POST has ended and its outcome is recorded; false while it is in "
                                         "flight (its row is written before the POST, so two senders never race)")
    at: dt.datetime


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
    outputs: list[OutputPublic] = Field(default_factory=list, description=(
        "once the job has ended (succeeded, failed or canceled): its main outputs (GLB, OBJ + MTL + textures, "
        "preview, Gaussians, draped / animation GLBs) with download URLs; empty while it runs and once it is gone"))
    callback_url: str | None = Field(None, description="where the job's end is POSTed")
    webhook_deliveries: list[WebhookDeliveryPublic] = Field(default_factory=list,
                                                            description="each POST of its webhook, oldest first")
    retained_until: dt.datetime | None = Field(None, description=(
        "when this ended job expires (its artifacts are removed, GARMENTDREAMER_JOB_RETENTION_S); null: kept"))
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


class ValidationIssue(BaseModel):
    loc: list[str | int] = Field(description="where: body / query / path / header, then the field's path")
    msg: str
    type: str | None = None


class ValidationErrorBody(BaseModel):
    """A 422: the first problem in ``error`` (its ``field`` named), every problem in ``detail``."""

    error: ErrorDetail
    detail: list[ValidationIssue] = Field(default_factory=list)
