"""Typed views of the service's JSON (the client's own; nothing is shared with the server code)."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any

TERMINAL_STATES = frozenset({"succeeded", "failed", "canceled", "deleted", "expired"})
"""``deleted`` and ``expired``: the record is kept, the job's artifacts are gone (downloads answer 410)."""


@dataclass(frozen=True)
class JobError:
    code: str
    message: str | None
    stage: str | None


@dataclass(frozen=True)
class StageRun:
    name: str
    state: str
    queue: str
    attempts: int
    seconds: float | None


@dataclass(frozen=True)
class Waiting:
    """The job's next stage is queued: ``position`` on its queue (1 = next), ``ahead`` tasks before it, ``eta_s``."""

    stage: str
    queue: str
    position: int
    ahead: int
    eta_s: float

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> "Waiting":
        return cls(str(data["stage"]), str(data.get("queue", "")), int(data["position"]), int(data["ahead"]),
                   float(data["eta_s"]))

    def describe(self) -> str:
        """``template: waiting (2 ahead, ~40 s)``."""
        return f"{self.stage}: waiting ({self.ahead} ahead, ~{_short_seconds(self.eta_s)})"


def _short_seconds(seconds: float) -> str:
    s = max(0, int(round(seconds)))
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s // 3600} h {(s % 3600) // 60:02d} min"


@dataclass(frozen=True)
class Output:
    """One main output of an ended job: ``kind`` (glb, obj_zip, obj, obj_material, obj_texture, obj_normal_map,
    preview, gaussians, gaussians_spz, draped_glb, animation_glb, pattern_json, pattern_svg, pattern_dxf,
    pattern_pdf), ``url`` (presigned S3, or the API's own path), ``expires_at`` (of a presigned URL; None: no
    expiry)."""

    name: str
    kind: str
    url: str
    size: int
    sha256: str
    expires_at: str | None

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> "Output":
        return cls(str(data["name"]), str(data["kind"]), str(data["url"]), int(data["size"]), str(data["sha256"]),
                   data.get("expires_at"))


@dataclass(frozen=True)
class WebhookDelivery:
    """One POST of the job's webhook: ``event`` (job.succeeded / job.failed / job.canceled), ``status_code``;
    ``sent`` is False while the POST is in flight (then ``status_code`` and ``error`` are still None)."""

    event: str
    attempt: int
    status_code: int | None
    error: str | None
    delivered: bool
    at: str
    sent: bool = True

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> "WebhookDelivery":
        return cls(str(data["event"]), int(data["attempt"]), data.get("status_code"), data.get("error"),
                   bool(data["delivered"]), str(data["at"]), bool(data.get("sent", True)))


@dataclass(frozen=True)
class Job:
    id: str
    state: str
    stage: str | None
    progress: float
    stage_progress: float
    queue_position: int | None
    error: JobError | None
    prompt: str
    seed: int
    preset: str
    options: dict[str, Any]
    stages: list[StageRun]
    created_at: str
    updated_at: str
    started_at: str | None
    finished_at: str | None
    waiting: Waiting | None = None
    outputs: list[Output] = field(default_factory=list)
    retained_until: str | None = None
    callback_url: str | None = None
    webhook_deliveries: list[WebhookDelivery] = field(default_factory=list)

    @property
    def done(self) -> bool:
        return self.state in TERMINAL_STATES

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> "Job":
        error = data.get("error")
        return cls(
            id=data["id"], state=data["state"], stage=data.get("stage"), progress=float(data.get("progress", 0.0)),
            stage_progress=float(data.get("stage_progress", 0.0)), queue_position=data.get("queue_position"),
            error=JobError(error["code"], error.get("message"), error.get("stage")) if error else None,
            prompt=data["prompt"], seed=data["seed"], preset=data["preset"], options=data.get("options") or {},
            stages=[StageRun(s["name"], s["state"], s["queue"], s["attempts"], s.get("seconds"))
                    for s in data.get("stages", [])],
            created_at=data["created_at"], updated_at=data["updated_at"], started_at=data.get("started_at"),
            finished_at=data.get("finished_at"),
            waiting=Waiting.from_json(data["waiting"]) if data.get("waiting") else None,
            outputs=[Output.from_json(item) for item in data.get("outputs") or []],
            retained_until=data.get("retained_until"),
            callback_url=data.get("callback_url"),
            webhook_deliveries=[WebhookDelivery.from_json(d) for d in data.get("webhook_deliveries") or []],
        )

    def output(self, kind: str) -> Output | None:
        """The first output of ``kind`` (e.g. ``glb``), or None."""
        return next((o for o in self.outputs if o.kind == kind), None)


@dataclass(frozen=True)
class JobPage:
    items: list[Job]
    next_cursor: str | None


@dataclass(frozen=True)
class Artifact:
    name: str
    stage: str
    file: str
    size_bytes: int
    sha256: str
    content_type: str
    preview: bool
    url: str

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> "Artifact":
        return cls(data["name"], data["stage"], data["file"], int(data["size_bytes"]), data["sha256"],
                   data["content_type"], bool(data["preview"]), data["url"])


@dataclass(frozen=True)
class Event:
    """One Server-Sent Event of a job: ``type`` (state, stage_started, progress, preview, stage_finished, waiting).

    ``id`` increases through the job's stored events; a ``waiting`` event is not stored and has id 0.
    """

    id: int
    type: str
    data: dict[str, Any] = field(default_factory=dict)

    @property
    def progress(self) -> float | None:
        value = self.data.get("progress")
        return float(value) if value is not None else None

    @property
    def ends_job(self) -> bool:
        return self.type == "state" and self.data.get("state") in TERMINAL_STATES

    @property
    def waiting(self) -> Waiting | None:
        """Set on a ``waiting`` event: the job's next stage is queued behind others."""
        return Waiting.from_json(self.data) if self.type == "waiting" else None

    def describe(self) -> str:
        """One line for a progress display: ``template: waiting (2 ahead, ~40 s)``, ``template 42%``, ``succeeded``."""
        waiting = self.waiting
        if waiting is not None:
            return waiting.describe()
        stage = str(self.data.get("stage") or "")
        if self.type == "state":
            return f"{stage}: {self.data.get('state')}" if stage and self.data.get("state") != "succeeded" else \
                str(self.data.get("state"))
        if self.type == "progress" and "stage_progress" in self.data:
            return f"{stage} {int(float(self.data['stage_progress']) * 100)}%"
        return stage


def event_from_sse(event_id: str | None, event_type: str | None, data: str) -> Event:
    payload = json.loads(data) if data else {}
    return Event(id=int(event_id or payload.get("id") or 0), type=event_type or payload.get("type", "message"),
                 data=payload)
