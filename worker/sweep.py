"""What each worker's sweeper does besides re-queueing orphans (``worker.execute.requeue_orphans``): it says which
queues it serves, re-sends stages whose message was lost, and fails jobs whose queue nobody serves.

A queued stage needs a message on its queue's broker (``worker.schedule``: a ticket for one slot). A message is lost
when the process that committed the stage dies before sending it (a worker between a stage's finish and the next
send, the API between its commit and its send), or when every send retry failed. Nothing would ever claim such a
stage, and its job would count against its key's active-job limit forever.
"""

from __future__ import annotations

import datetime as dt
from collections import defaultdict
from collections.abc import Callable

from sqlalchemy import select

from worker import jobs, plugins
from worker.db import ACTIVE_STATES, Job, StageRun, WorkerBeat, as_utc, session_scope, utcnow
from worker.notify import notify_job
from worker.settings import Settings

BEAT_FRESH_SWEEPS = 3
"""A worker whose beat is older than this many sweep intervals (plus a margin) is taken for gone."""
BEAT_MARGIN_S = 5.0


def sweep_interval_s(settings: Settings) -> float:
    return max(settings.stage_lease_s / 2, 0.5)


def beat(settings: Settings, worker: str, queues: list[str]) -> None:
    """Record that ``worker`` is alive, serves ``queues`` and can run the plug-ins whose models it has."""
    with session_scope(settings.resolved_database_url()) as session:
        session.merge(WorkerBeat(name=worker, queues=",".join(sorted(queues)),
                                 plugins=",".join(plugins.local_plugins()), seen_at=utcnow()))


def live_beats(settings: Settings, now: dt.datetime | None = None) -> list[WorkerBeat]:
    now = now or utcnow()
    fresh = now - dt.timedelta(seconds=BEAT_FRESH_SWEEPS * sweep_interval_s(settings) + BEAT_MARGIN_S)
    with session_scope(settings.resolved_database_url()) as session:
        return list(session.scalars(select(WorkerBeat).where(WorkerBeat.seen_at >= fresh)))


def served_queues(settings: Settings, now: dt.datetime | None = None) -> set[str]:
    """Queues some live worker serves (by their beats)."""
    return {queue for row in live_beats(settings, now) for queue in row.queues.split(",") if queue}


def offered_plugins(settings: Settings) -> set[str]:
    """Plug-ins some live worker can run; with no live worker yet (one starting), what this machine has."""
    beats = live_beats(settings)
    if not beats:
        return set(plugins.local_plugins())
    return {name for row in beats for name in (row.plugins or "").split(",") if name}


def _waiting_runs(settings: Settings, older_than_s: float, now: dt.datetime) -> list[StageRun]:
    cutoff = now - dt.timedelta(seconds=older_than_s)
    with session_scope(settings.resolved_database_url()) as session:
        return list(session.scalars(
            select(StageRun).join(Job, Job.id == StageRun.job_id)
            .where(StageRun.state == "queued", StageRun.queued_at < cutoff, Job.state.in_(ACTIVE_STATES))
            .order_by(StageRun.queued_at)
        ))


_resent_at: dict[tuple[str, str], dt.datetime] = {}
"""(job id, stage) -> when this process last sent it again. A message that a worker has taken but not yet started
(Celery reserves it; e.g. while its pool child is starting) is not on the broker's queue either, so without this the
fault campaign saw one stage re-sent at every sweep, a new message every 2 s, until the worker got to it."""


def lost_messages(settings: Settings, broker_count: Callable[[str], int],
                  now: dt.datetime | None = None) -> list[tuple[str, str]]:
    """(job id, stage) to send again: per queue, as many of the longest-waiting stages as the broker lacks.

    Only stages queued for ``stage_resend_after_s`` count, so a send in progress is never doubled, and a stage this
    process re-sent is re-sent again only after as long; an extra message would be harmless anyway (it finds
    nothing to claim, or the scheduler's next stage).
    """
    now = now or utcnow()
    again_after = dt.timedelta(seconds=settings.stage_resend_after_s)
    for key, at in list(_resent_at.items()):
        if now - at > 10 * again_after:
            del _resent_at[key]
    by_queue: dict[str, list[StageRun]] = defaultdict(list)
    for run in _waiting_runs(settings, settings.stage_resend_after_s, now):
        by_queue[run.queue].append(run)
    resend = []
    for queue, runs in by_queue.items():
        missing = len(runs) - broker_count(queue)
        for run in runs[:max(0, missing)]:
            key = (run.job_id, run.stage)
            if key in _resent_at and now - _resent_at[key] < again_after:
                continue
            _resent_at[key] = now
            resend.append(key)
    return resend


def fail_unserved(settings: Settings, now: dt.datetime | None = None) -> list[str]:
    """Fail every job whose next stage waited ``unserved_fail_after_s`` on a queue no live worker serves."""
    now = now or utcnow()
    served = served_queues(settings, now)
    failed = []
    for run in _waiting_runs(settings, settings.unserved_fail_after_s, now):
        if run.queue in served:
            continue
        waited = (now - as_utc(run.queued_at)).total_seconds()
        with session_scope(settings.resolved_database_url()) as session:
            jobs.fail_queued_stage(
                session, run.job_id, run.stage, code="no_worker",
                message=f"no worker serves the {run.queue!r} queue that stage {run.stage!r} needs (waited "
                        f"{waited:.0f} s); start a worker with -Q {run.queue}, or resubmit")
        notify_job(settings, run.job_id, 0)
        failed.append(run.job_id)
    return failed
