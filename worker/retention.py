"""Deleting and expiring jobs: the record is kept (state ``deleted`` or ``expired``), its stored objects go.

Two steps, so that a store outage never blocks a delete: the state changes in one transaction (a running job is
canceled first, and downloads answer 410 from then on), then every object under the job's prefix is removed, the
recorded ones and any an attempt left unrecorded. If the store cannot be reached then, ``removed_at`` stays unset
and the workers' sweepers remove them later (``remove_pending``). A stage that was still running stores nothing
that stays: it checks the job under its row lock before recording, and removes what it uploaded if the job is gone.
"""

from __future__ import annotations

import datetime as dt
import logging

from sqlalchemy import delete, update

from worker import jobs
from worker.db import Artifact, GONE_STATES, Job, session_scope, utcnow
from worker.notify import notify_job
from worker.settings import Settings
from worker.store import ArtifactStore, StoreUnavailable, job_prefix

log = logging.getLogger(__name__)

SWEEP_BATCH = 100
"""Jobs one sweep expires (or finishes removing) at most; the next sweep takes the rest."""


def remove_objects(settings: Settings, store: ArtifactStore, job_id: str) -> bool:
    """Remove every stored object of a gone job and its artifact records; False if the store was unreachable."""
    try:
        count = store.delete_prefix(job_prefix(job_id))
    except StoreUnavailable as exc:
        log.warning("objects of job %s not removed yet (the sweeper retries): %s", job_id, exc)
        return False
    with session_scope(settings.resolved_database_url()) as session:
        session.execute(delete(Artifact).where(Artifact.job_id == job_id))
        session.execute(update(Job).where(Job.id == job_id, Job.state.in_(GONE_STATES)).values(removed_at=utcnow()))
    log.info("job %s: %d stored objects removed", job_id, count)
    return True


def delete_job(settings: Settings, store: ArtifactStore, job_id: str) -> bool:
    """``DELETE /v1/jobs/{id}``: mark the job deleted, then remove its objects. False if it was gone already."""
    with session_scope(settings.resolved_database_url()) as session:
        removed = jobs.remove_job(session, job_id, state="deleted") is not None
    if removed:
        notify_job(settings, job_id, 0)
    # a job gone earlier whose objects are still there (the store was down) is tried again too
    remove_objects(settings, store, job_id)
    return removed


def expire_due(settings: Settings, store: ArtifactStore, now: dt.datetime | None = None) -> list[str]:
    """Expire every ended job that ended ``job_retention_s`` ago (none when that is 0); returns their ids."""
    if settings.job_retention_s <= 0:
        return []
    cutoff = (now or utcnow()) - dt.timedelta(seconds=settings.job_retention_s)
    url = settings.resolved_database_url()
    with session_scope(url) as session:
        due = jobs.due_for_expiry(session, cutoff, SWEEP_BATCH)
    expired = []
    for job_id in due:
        with session_scope(url) as session:
            if not jobs.expire_if_due(session, job_id, cutoff):
                continue
        notify_job(settings, job_id, 0)
        remove_objects(settings, store, job_id)
        expired.append(job_id)
    return expired


def remove_pending(settings: Settings, store: ArtifactStore) -> list[str]:
    """Finish removing the objects of gone jobs whose removal the store's absence interrupted."""
    with session_scope(settings.resolved_database_url()) as session:
        pending = jobs.removal_pending(session, SWEEP_BATCH)
    return [job_id for job_id in pending if remove_objects(settings, store, job_id)]
