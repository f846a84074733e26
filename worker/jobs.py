"""Job-record operations shared by the API (create, read, cancel) and the workers (claim, progress, finish).

Every state change writes a ``JobEvent`` in the same transaction, so the SSE stream replays exactly what happened.
"""

from __future__ import annotations

import datetime as dt
import hashlib
import json
import uuid
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from sqlalchemy import bindparam, func, insert, select, update
from sqlalchemy.orm import Session, make_transient_to_detached

from pipeline.registry import plan
from pipeline.stage import JobParams
from worker import routing
from worker.db import (ACTIVE_STATES, ENDED_STATES, GONE_STATES, TERMINAL_STATES, Artifact, Job, JobEvent, StageRun,
                       as_utc, utcnow)


JOB_INPUT_STAGE = "input"
"""Files a job brings with it (an uploaded capture) are stored as ``jobs/<id>/input/<file>`` and recorded as its
artifacts of this stage name; every stage may read them, after the files of the stages before it."""


def owner_of(api_key: str | None) -> str:
    """What a job records as its owner: the key's sha256 (``anonymous`` without auth)."""
    return hashlib.sha256(api_key.encode()).hexdigest() if api_key else "anonymous"


def request_digest(params: JobParams, callback_url: str | None = None) -> str:
    """What an Idempotency-Key replay must match (a job without a callback hashes as before callbacks existed)."""
    request = params.to_dict() if callback_url is None else {**params.to_dict(), "callback_url": callback_url}
    return hashlib.sha256(json.dumps(request, sort_keys=True).encode()).hexdigest()


def add_event(session: Session, job: Job, event_type: str, **data: Any) -> JobEvent:
    """Store one event of ``job``; its id (the SSE id) is added to the payload when it is read."""
    record = JobEvent(job_id=job.id, type=event_type, data=_event_data(job, event_type, data))
    session.add(record)
    return record


def _event_data(job: Job, event_type: str, data: dict[str, Any]) -> dict[str, Any]:
    for name in ("progress", "stage_progress"):
        if isinstance(data.get(name), float):
            data[name] = round(data[name], 4)
    return {"type": event_type, "job_id": job.id, **data}


def _state_event_data(job: Job) -> dict[str, Any]:
    return _event_data(job, "state", {"state": job.state, "stage": job.stage, "progress": job.progress,
                                      "error": error_of(job)})


def _state_event(session: Session, job: Job) -> None:
    session.add(JobEvent(job_id=job.id, type="state", data=_state_event_data(job)))


def error_of(job: Job) -> dict[str, Any] | None:
    if job.error_code is None:
        return None
    return {"code": job.error_code, "message": job.error_message, "stage": job.error_stage}


def create_job(session: Session, *, owner: str, params: JobParams, idempotency_key: str | None,
               callback_url: str | None = None) -> Job:
    """A queued job with one stage run per planned stage, the first queued (the caller commits, then enqueues)."""
    return new_job(session, owner=owner, params=params, idempotency_key=idempotency_key,
                   callback_url=callback_url)[0]


@dataclass(frozen=True)
class InsertedRun:
    """A stage run as a submit inserted it: what its reply shows (``job_public``, ``waiting_of``) without reading
    it back, and without building an ORM object per stage (a tenth of a submit's time with eight stages)."""

    job_id: str
    stage: str
    position: int
    queue: str
    state: str
    queued_at: dt.datetime | None
    attempts: int = 0
    seconds: float | None = None


def new_job(session: Session, *, owner: str, params: JobParams, idempotency_key: str | None,
            callback_url: str | None = None) -> tuple[Job, list[InsertedRun]]:
    """``create_job``, and its stage runs as they were inserted (no ids): what the submit's reply shows without
    reading them back."""
    until = params.options.get("until")
    stages = plan(until, params.options, params.preset)
    now = utcnow()
    values = dict(
        id=uuid.uuid4().hex,
        owner=owner,
        idempotency_key=idempotency_key,
        request_sha256=request_digest(params, callback_url),
        callback_url=callback_url,
        state="queued",
        stage=stages[0].name,
        progress=0.0,
        stage_progress=0.0,
        params=params.to_dict(),
        plan=[s.name for s in stages],
        preset=params.preset,
        drapes=any(s.name == "drape" for s in stages),
        error_code=None, error_message=None, error_stage=None, started_at=None, finished_at=None, removed_at=None,
        created_at=now, updated_at=now, webhook_done=False,
    )
    # Core INSERTs, then the job attached as loaded: the ORM's unit of work for one new job and its first event
    # cost more than the statements themselves (a third of a submit's database time). Every column is given, so
    # nothing is expired and re-read; later changes to the job are tracked as on any loaded one.
    seq = session.execute(_INSERT_JOB, values).scalar_one()
    job = Job(seq=seq, **values)
    make_transient_to_detached(job)
    session.add(job)
    # One INSERT for all the stage runs: as ORM objects each was its own statement (SQLite's RETURNING keeps no
    # row order, so the ORM inserts one row at a time to learn each id); nothing here needs their ids.
    rows = [
        {"job_id": job.id, "stage": stage.name, "position": position, "queue": stage.queue,
         "state": "queued" if position == 0 else "pending", "queued_at": now if position == 0 else None}
        for position, stage in enumerate(stages)
    ]
    session.execute(insert(StageRun.__table__), rows)
    session.execute(insert(JobEvent.__table__), {"job_id": job.id, "type": "state", "data": _state_event_data(job),
                                                 "created_at": now})
    return job, [InsertedRun(**row) for row in rows]


_INSERT_JOB = insert(Job.__table__).returning(Job.__table__.c.seq)


def find_idempotent(session: Session, owner: str, idempotency_key: str) -> Job | None:
    return session.scalar(select(Job).where(Job.owner == owner, Job.idempotency_key == idempotency_key))


def get_owned_job(session: Session, job_id: str, owner: str) -> Job | None:
    """The job if ``owner`` owns it; another key's job reads as missing."""
    return session.scalar(select(Job).where(Job.id == job_id, Job.owner == owner))


_COUNT_ACTIVE = select(func.count()).select_from(Job).where(Job.owner == bindparam("owner"),
                                                            Job.state.in_(ACTIVE_STATES))
"""Built once: building it cost more than running it (it runs on every submit)."""


def count_active(session: Session, owner: str) -> int:
    return session.connection().execute(_COUNT_ACTIVE, {"owner": owner}).scalar() or 0


def list_jobs(session: Session, owner: str, *, state: str | None, limit: int, cursor: int | None) -> list[Job]:
    """The owner's jobs, newest first; ``cursor`` is the ``seq`` of the last job of the previous page."""
    query = select(Job).where(Job.owner == owner)
    if state:
        query = query.where(Job.state == state)
    if cursor is not None:
        query = query.where(Job.seq < cursor)
    return list(session.scalars(query.order_by(Job.seq.desc()).limit(limit)))


def stage_runs(session: Session, job_id: str) -> list[StageRun]:
    return list(session.scalars(select(StageRun).where(StageRun.job_id == job_id).order_by(StageRun.position)))


def artifacts_of(session: Session, job_id: str) -> list[Artifact]:
    return list(session.scalars(select(Artifact).where(Artifact.job_id == job_id).order_by(Artifact.id)))


def find_artifact(session: Session, job_id: str, name: str) -> Artifact | None:
    """By ``<stage>/<file>``, or by bare ``<file>``: the newest non-preview one of that name."""
    if "/" in name:
        return session.scalar(select(Artifact).where(Artifact.job_id == job_id, Artifact.name == name))
    return session.scalar(
        select(Artifact)
        .where(Artifact.job_id == job_id, Artifact.file == name, Artifact.preview.is_(False))
        .order_by(Artifact.id.desc())
        .limit(1)
    )


def events_after(session: Session, job_id: str, after_id: int, limit: int = 500) -> list[JobEvent]:
    return list(
        session.scalars(
            select(JobEvent).where(JobEvent.job_id == job_id, JobEvent.id > after_id).order_by(JobEvent.id).limit(limit)
        )
    )


def mark_queued(session: Session, job_id: str, stage: str, queue: str | None = None) -> None:
    """The stage's task is about to be sent (called in the transaction that precedes the send); ``queue``: where
    it goes (``worker.routing``), else where it was planned."""
    values: dict[str, Any] = {"state": "queued", "queued_at": utcnow()}
    if queue is not None:
        values["queue"] = queue
    session.execute(
        update(StageRun)
        .where(StageRun.job_id == job_id, StageRun.stage == stage, StageRun.state.in_(("pending", "queued")))
        .values(**values)
    )


def cancel_job(session: Session, job: Job) -> bool:
    """Cancel a queued or running job now; the running stage notices within a progress tick. False if it had ended."""
    job = lock_job(session, job.id)
    if job.state in TERMINAL_STATES:
        return False
    now = utcnow()
    job.state = "canceled"
    job.finished_at = now
    job.updated_at = now
    job.error_code, job.error_message, job.error_stage = "canceled", "canceled by the caller", job.stage
    session.execute(
        update(StageRun)
        .where(StageRun.job_id == job.id, StageRun.state.in_(("pending", "queued")))
        .values(state="canceled", finished_at=now)
    )
    _state_event(session, job)
    return True


def remove_job(session: Session, job_id: str, *, state: str) -> Job | None:
    """Mark a job ``deleted`` or ``expired`` (an active one is canceled first); its stored objects are removed after
    the commit (``worker.retention.remove_objects``). None: no such job, or it is gone already."""
    job = lock_job(session, job_id)
    if job is None or job.state in GONE_STATES:
        return None
    if job.state in ACTIVE_STATES:
        cancel_job(session, job)
    job.state = state
    job.updated_at = utcnow()
    job.removed_at = None
    _state_event(session, job)
    return job


def expire_if_due(session: Session, job_id: str, cutoff: dt.datetime) -> bool:
    """Expire the job if it is still an ended one that ended before ``cutoff`` (another sweeper may have been
    first, or it was deleted meanwhile)."""
    job = lock_job(session, job_id)
    if job is None or job.state not in ENDED_STATES or job.finished_at is None or as_utc(job.finished_at) >= cutoff:
        return False
    return remove_job(session, job_id, state="expired") is not None


def due_for_expiry(session: Session, cutoff: dt.datetime, limit: int) -> list[str]:
    return list(session.scalars(select(Job.id).where(Job.state.in_(ENDED_STATES), Job.finished_at < cutoff)
                                .order_by(Job.finished_at).limit(limit)))


def removal_pending(session: Session, limit: int) -> list[str]:
    """Gone jobs whose objects are not all removed yet (the store was unreachable when they went)."""
    return list(session.scalars(select(Job.id).where(Job.state.in_(GONE_STATES), Job.removed_at.is_(None))
                                .order_by(Job.seq).limit(limit)))


def fail_job(session: Session, job: Job, *, code: str, message: str, stage: str | None) -> None:
    now = utcnow()
    job.state = "failed"
    job.error_code, job.error_message, job.error_stage = code, message, stage
    job.finished_at = job.updated_at = now
    session.execute(
        update(StageRun)
        .where(StageRun.job_id == job.id, StageRun.state.in_(("pending", "queued")))
        .values(state="canceled", finished_at=now)
    )
    _state_event(session, job)


# ---- worker side ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Claim:
    """A worker's hold on one stage run; only the holder of ``token`` may renew or finish it."""

    job_id: str
    stage: str
    token: str
    attempt: int


def claim_stage(session: Session, job_id: str, stage: str, *, worker: str, lease_s: float) -> Claim | None:
    """Take a queued stage, or a running one whose lease ran out (its worker died). None: not ours to run."""
    now = utcnow()
    token = uuid.uuid4().hex
    job = lock_job(session, job_id)  # every writer locks the job row first: one lock order, no deadlocks
    if job is None or job.state in TERMINAL_STATES:
        return None
    result = session.execute(
        update(StageRun)
        .where(
            StageRun.job_id == job_id,
            StageRun.stage == stage,
            (StageRun.state == "queued") | ((StageRun.state == "running") & (StageRun.lease_expires_at < now)),
        )
        .values(
            state="running",
            attempts=StageRun.attempts + 1,
            claim_token=token,
            worker=worker,
            started_at=now,
            lease_expires_at=now + dt.timedelta(seconds=lease_s),
        )
    )
    if result.rowcount != 1:
        return None
    run = session.scalar(select(StageRun).where(StageRun.job_id == job_id, StageRun.stage == stage))
    position = job.plan.index(stage)
    job.stage, job.stage_progress = stage, 0.0
    job.progress = position / len(job.plan)
    job.updated_at = now
    if job.state == "queued":
        job.state, job.started_at = "running", now
        _state_event(session, job)
    add_event(session, job, "stage_started", stage=stage, attempt=run.attempts, progress=job.progress)
    return Claim(job_id=job_id, stage=stage, token=token, attempt=run.attempts)


def renew_lease(session: Session, claim: Claim, lease_s: float) -> bool:
    result = session.execute(
        update(StageRun)
        .where(StageRun.job_id == claim.job_id, StageRun.stage == claim.stage, StageRun.claim_token == claim.token,
               StageRun.state == "running")
        .values(lease_expires_at=utcnow() + dt.timedelta(seconds=lease_s))
    )
    return result.rowcount == 1


def release_claim(session: Session, claim: Claim) -> None:
    """Give a stage back to the queue (a transient error; the task retries). Not counted as an attempt."""
    touch_job(session, claim.job_id)
    session.execute(
        update(StageRun)
        .where(StageRun.job_id == claim.job_id, StageRun.stage == claim.stage, StageRun.claim_token == claim.token)
        .values(state="queued", claim_token=None, lease_expires_at=None, attempts=StageRun.attempts - 1)
    )


def fail_queued_stage(session: Session, job_id: str, stage: str, *, code: str, message: str) -> None:
    """Fail a job whose next stage cannot be run (e.g. the store stayed unreachable through every retry)."""
    job = lock_job(session, job_id)
    if job is None or job.state in TERMINAL_STATES:
        return
    session.execute(update(StageRun).where(StageRun.job_id == job_id, StageRun.stage == stage)
                    .values(state="failed", finished_at=utcnow()))
    fail_job(session, job, code=code, message=message, stage=stage)


def record_progress(session: Session, claim: Claim, stage_fraction: float, message: str, store_event: bool) -> None:
    job = job_by_id(session, claim.job_id)
    if job is None or job.state in TERMINAL_STATES:
        return
    position = job.plan.index(claim.stage)
    job.stage_progress = stage_fraction
    job.progress = (position + stage_fraction) / len(job.plan)
    job.updated_at = utcnow()
    if store_event:
        add_event(session, job, "progress", stage=claim.stage, stage_progress=round(stage_fraction, 4),
                  progress=round(job.progress, 4), message=message)


def touch_job(session: Session, job_id: str) -> None:
    """Mark the job record changed (``updated_at``) when only one of its stage runs did: a stage run's state and
    attempts are part of the job's public body, which the API caches while ``updated_at`` stays the same
    (``api.job_cache``). Taken first, as ``lock_job`` is, so every writer locks the job row before its runs."""
    session.execute(update(Job).where(Job.id == job_id).values(updated_at=utcnow()))


def lock_job(session: Session, job_id: str) -> Job | None:
    """The job row, locked until commit (PostgreSQL; SQLite serialises writers anyway)."""
    return session.scalar(select(Job).where(Job.id == job_id).with_for_update().execution_options(
        populate_existing=True))


def job_by_id(session: Session, job_id: str) -> Job | None:
    return session.scalar(select(Job).where(Job.id == job_id))


def is_canceled(session: Session, job_id: str) -> bool:
    """The job was canceled, deleted or expired: a stage still running for it should stop."""
    return session.scalar(select(Job.state).where(Job.id == job_id)) in {"canceled", *GONE_STATES}


def record_artifact(session: Session, job_id: str, *, stage: str, file: str, name: str, key: str, size_bytes: int,
                    sha256: str, content_type: str, preview: bool) -> Artifact:
    artifact = Artifact(job_id=job_id, name=name, stage=stage, file=file, key=key, size_bytes=size_bytes,
                        sha256=sha256, content_type=content_type, preview=preview)
    session.add(artifact)
    session.flush()
    return artifact


def finish_stage(session: Session, claim: Claim, *, seconds: float, files: Sequence[str],
                 served_queues: set[str] | None = None) -> str | None:
    """Mark the stage done (if the claim still holds) and return the next stage to enqueue, or None.

    ``served_queues`` (the queues live workers serve) routes the next stage (``worker.routing``); None keeps the
    queue it was planned on."""
    now = utcnow()
    job = lock_job(session, claim.job_id)
    result = session.execute(
        update(StageRun)
        .where(StageRun.job_id == claim.job_id, StageRun.stage == claim.stage, StageRun.claim_token == claim.token,
               StageRun.state == "running")
        .values(state="succeeded", finished_at=now, seconds=seconds, lease_expires_at=None)
    )
    if result.rowcount != 1:
        return None
    position = job.plan.index(claim.stage)
    if job.state in TERMINAL_STATES:
        return None
    job.progress = (position + 1) / len(job.plan)
    job.stage_progress = 1.0
    job.updated_at = now
    add_event(session, job, "stage_finished", stage=claim.stage, seconds=round(seconds, 4), files=list(files),
              progress=round(job.progress, 4))
    if position + 1 < len(job.plan):
        next_stage = job.plan[position + 1]
        job.stage, job.stage_progress = next_stage, 0.0
        queue = routing.queue_for(next_stage, served_queues) if served_queues is not None else None
        mark_queued(session, job.id, next_stage, queue)
        return next_stage
    job.state, job.finished_at = "succeeded", now
    _state_event(session, job)
    return None


def end_stage(session: Session, claim: Claim, *, state: str, code: str, message: str) -> None:
    """A stage stopped without finishing: ``canceled`` (the job already is) or ``failed`` (the job fails)."""
    now = utcnow()
    job = lock_job(session, claim.job_id)
    job.updated_at = now  # the stage's state is part of the job's public body (a canceled job's running stage)
    session.execute(
        update(StageRun)
        .where(StageRun.job_id == claim.job_id, StageRun.stage == claim.stage, StageRun.claim_token == claim.token)
        .values(state=state, finished_at=now, lease_expires_at=None)
    )
    if state == "failed" and job.state not in TERMINAL_STATES:
        fail_job(session, job, code=code, message=message, stage=claim.stage)


def orphaned_runs(session: Session, now: dt.datetime | None = None) -> list[StageRun]:
    """Running stages whose lease ran out: their worker died mid-stage."""
    now = now or utcnow()
    return list(session.scalars(
        select(StageRun).join(Job, Job.id == StageRun.job_id)
        .where(StageRun.state == "running", StageRun.lease_expires_at < now, Job.state.in_(ACTIVE_STATES))
    ))
