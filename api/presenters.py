"""Job records -> public bodies."""

from __future__ import annotations

from sqlalchemy.orm import Session

from api.schemas import ArtifactPublic, JobError, JobPublic, StagePublic
from worker import jobs
from worker.db import Artifact, Job, as_utc


def job_public(session: Session, job: Job) -> JobPublic:
    error = jobs.error_of(job)
    return JobPublic(
        id=job.id,
        state=job.state,
        stage=job.stage,
        progress=round(job.progress, 4),
        stage_progress=round(job.stage_progress, 4),
        queue_position=jobs.queue_position(session, job),
        error=JobError(**error) if error else None,
        prompt=job.params["prompt"],
        seed=job.params["seed"],
        preset=job.params["preset"],
        options=job.params.get("options") or {},
        stages=[
            StagePublic(name=r.stage, state=r.state, queue=r.queue, attempts=r.attempts, seconds=r.seconds)
            for r in jobs.stage_runs(session, job.id)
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
