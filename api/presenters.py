"""Job records -> public bodies."""

from __future__ import annotations

from sqlalchemy.orm import Session

from api.schemas import ArtifactPublic, JobError, JobPublic, StagePublic, WaitingPublic
from worker import jobs, schedule
from worker.db import Artifact, Job, as_utc
from worker.settings import get_settings


def job_public(session: Session, job: Job, lane_aging_s: float | None = None) -> JobPublic:
    """The public body; ``lane_aging_s`` defaults to this process's setting (the workers read the same variable)."""
    error = jobs.error_of(job)
    aging = lane_aging_s if lane_aging_s is not None else get_settings().lane_aging_s
    runs = jobs.stage_runs(session, job.id)
    waiting = schedule.waiting_of(session, job, lane_aging_s=aging, runs=runs)
    return JobPublic(
        id=job.id,
        state=job.state,
        stage=job.stage,
        progress=round(job.progress, 4),
        stage_progress=round(job.stage_progress, 4),
        queue_position=waiting.position if waiting else None,
        waiting=WaitingPublic(**waiting.__dict__) if waiting else None,
        error=JobError(**error) if error else None,
        prompt=job.params["prompt"],
        seed=job.params["seed"],
        preset=job.params["preset"],
        options=job.params.get("options") or {},
        stages=[
            StagePublic(name=r.stage, state=r.state, queue=r.queue, attempts=r.attempts, seconds=r.seconds)
            for r in runs
        ],
        created_at=as_utc(job.created_at),
        updated_at=as_utc(job.updated_at),
        started_at=as_utc(job.started_at),
        finished_at=as_utc(job.finished_at),
    )


def artifact_public(job_id: str, artifact: Artifact) -> ArtifactPublic:
    return ArtifactPublic(
        name=artifact.name,
        stage=artifact.stage,
        file=artifact.file,
        size_bytes=artifact.size_bytes,
        sha256=artifact.sha256,
        content_type=artifact.content_type,
        preview=artifact.preview,
        created_at=as_utc(artifact.created_at),
        url=f"/v1/jobs/{job_id}/artifacts/{artifact.name}",
    )
