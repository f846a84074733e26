"""Job records -> public bodies."""

from __future__ import annotations

import datetime as dt
from collections.abc import Sequence

from sqlalchemy.orm import Session

from api.schemas import (ArtifactPublic, JobError, JobPublic, OutputPublic, StagePublic, WaitingPublic,
                         WebhookDeliveryPublic)
from worker import jobs, outputs, queue_rank, webhooks
from worker.db import ENDED_STATES, Artifact, Job, StageRun, as_utc, utcnow
from worker.jobs import InsertedRun
from worker.settings import Settings, get_settings
from worker.store import ArtifactStore


def job_public(session: Session, job: Job, *, store: ArtifactStore | None = None,
               settings: Settings | None = None,
               runs: Sequence[StageRun | InsertedRun] | None = None) -> JobPublic:
    """The public body. ``store``: where output URLs point (None: the API's own download paths); ``settings``
    default to this process's (the workers read the same variables); ``runs``: the job's stage runs in order when
    the caller has them (a submit: the rows it inserted)."""
    settings = settings or get_settings()
    error = jobs.error_of(job)
    aging = settings.lane_aging_s
    if runs is None:
        runs = jobs.stage_runs(session, job.id)
    waiting = queue_rank.waiting_of(session, job, lane_aging_s=aging, runs=runs)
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
        outputs=job_outputs(session, job, store, settings),
        callback_url=job.callback_url,
        webhook_deliveries=[
            WebhookDeliveryPublic(event=d.event, attempt=d.attempt, status_code=d.status_code, error=d.error,
                                  delivered=d.delivered, sent=d.seconds is not None, at=as_utc(d.created_at))
            for d in webhooks.deliveries_of(session, job.id)
        ] if job.callback_url else [],
        retained_until=retained_until(job, settings),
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
        url=download_path(job_id, artifact),
    )


def job_outputs(session: Session, job: Job, store: ArtifactStore | None, settings: Settings) -> list[OutputPublic]:
    """An ended job's main outputs; a presigned URL expires ``s3_presign_expiry_s`` from now (counted from just
    before signing, so the stated expiry is never later than the real one)."""
    if job.state not in ENDED_STATES:
        return []
    found = outputs.main_outputs(jobs.artifacts_of(session, job.id))
    if not found:
        return []
    signed_at = utcnow()
    items = []
    for kind, artifact in found:
        url = store.presigned_url(artifact.key) if store is not None else None
        expires_at = signed_at + dt.timedelta(seconds=settings.s3_presign_expiry_s) if url is not None else None
        items.append(OutputPublic(name=artifact.name, kind=kind, url=url or download_path(job.id, artifact),
                                  size=artifact.size_bytes, sha256=artifact.sha256, expires_at=expires_at))
    return items


def retained_until(job: Job, settings: Settings) -> dt.datetime | None:
    if settings.job_retention_s <= 0 or job.state not in ENDED_STATES or job.finished_at is None:
        return None
    return as_utc(job.finished_at) + dt.timedelta(seconds=settings.job_retention_s)


def download_path(job_id: str, artifact: Artifact) -> str:
    """The API's own download path of an artifact (streams it, or redirects to a presigned S3 URL)."""
    return f"/v1/jobs/{job_id}/artifacts/{artifact.name}"
