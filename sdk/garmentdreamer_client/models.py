"""Typed views of the service's JSON (the client's own; nothing is shared with the server code)."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any

TERMINAL_STATES = frozenset({"succeeded", "failed", "canceled"})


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
        )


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
    """One Server-Sent Event of a job: ``type`` (state, stage_started, progress, preview, stage_finished)."""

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


def event_from_sse(event_id: str | None, event_type: str | None, data: str) -> Event:
    payload = json.loads(data) if data else {}
    return Event(id=int(event_id or payload.get("id") or 0), type=event_type or payload.get("type", "message"),
                 data=payload)
