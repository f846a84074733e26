"""The Celery tasks: one per pipeline stage, each taking only a job id, each sending the next stage when done.

Registered from ``pipeline.registry.STAGES`` in one loop (no import-order registration); the queue of each comes
from the routing table in ``worker.celery_config``. With the fair scheduler (the default) a message is a ticket
for one slot on its queue: the task runs whichever queued stage ``worker.schedule`` puts first, which may belong to
another job than the message names; with ``scheduler=fifo`` it runs the one it names, in the broker's order.
"""

from __future__ import annotations

import logging
import threading

from celery import Task
from celery.signals import worker_process_init, worker_ready, worker_shutdown
from sqlalchemy import select
from sqlalchemy.exc import OperationalError

from pipeline.registry import STAGES, get_stage
from worker import retention, schedule, sweep, webhooks
from worker.celery_app import app, stage_task_name
from worker.db import StageRun, session_scope
from worker.execute import StageExecution, TransientError, give_up_stage, requeue_orphans
from worker.settings import Settings, get_settings
from worker.store import make_store

log = logging.getLogger(__name__)

MAX_TRANSIENT_RETRIES = 6
SEND_RETRY_POLICY = {"max_retries": 10, "interval_start": 0.5, "interval_step": 1.0, "interval_max": 10.0}


def _run_queue(job_id: str, stage: str) -> str | None:
    with session_scope(get_settings().resolved_database_url()) as session:
        return session.scalar(select(StageRun.queue).where(StageRun.job_id == job_id, StageRun.stage == stage))


def send_stage(job_id: str, stage: str) -> None:
    """Enqueue ``stage`` of ``job_id`` on the queue its run was given (``worker.routing``; else the routing
    table's); retried while the broker is down."""
    queue = _run_queue(job_id, stage)
    options = {"queue": queue} if queue else {}
    app.send_task(stage_task_name(stage), args=[job_id], retry=True, retry_policy=SEND_RETRY_POLICY, **options)


MAX_PICKS = 20
"""Claims one ticket tries before it gives up (each failed claim means another worker took that stage)."""


def _choose(settings: Settings, queue: str, skip: set[tuple[str, str]]) -> tuple[str, str] | None:
    """The scheduler's first queued stage run on ``queue`` (None: nothing queued there but what ``skip`` holds)."""
    try:
        with session_scope(settings.resolved_database_url()) as session:
            return schedule.next_run(session, queue, lane_aging_s=settings.lane_aging_s, skip=skip)
    except OperationalError as exc:
        raise TransientError(str(exc)) from exc


def _run_ticket(worker: str, queue: str, named: tuple[str, str]) -> tuple[str, str | None]:
    """Claim and run one stage; returns (job id, next stage to send or None)."""
    settings = get_settings()
    skip: set[tuple[str, str]] = set()
    for _ in range(MAX_PICKS):
        chosen = _choose(settings, queue, skip) if settings.scheduler == "fair" else None
        job_id, stage = chosen or named  # nothing else queued: the named run (a redelivery may still claim it)
        execution = StageExecution(settings, make_store(settings), job_id, stage, worker=worker, lease_keeper=True)
        try:
            next_stage = execution.run()
        except TransientError as exc:
            exc.job_id, exc.stage = job_id, stage  # which run the retry (or the give-up) is about
            raise
        if execution.claim is not None or chosen is None:
            return job_id, next_stage
        skip.add((job_id, stage))  # another worker claimed it between the pick and the claim: pick again
    return named[0], None


def _make_stage_task(stage_name: str) -> Task:
    settings = get_settings()
    # Any slot may run any stage of its queue (and stages move between queues, worker.routing), so the Celery
    # limits are the longest stage's; each stage's own soft limit is enforced by its execution (worker.execute),
    # the hard one by this and the orphan sweep.
    soft = max(settings.soft_limit_s(s.name) for s in STAGES)
    hard = max(settings.hard_limit_s(s.name) for s in STAGES)

    def run_stage(self: Task, job_id: str) -> None:
        # the queue this ticket came from: its slot runs that queue's next stage
        queue = (self.request.delivery_info or {}).get("routing_key") or get_stage(stage_name).queue
        try:
            ran_job, next_stage = _run_ticket(self.request.hostname or "worker", queue, (job_id, stage_name))
        except TransientError as exc:
            if self.request.retries >= MAX_TRANSIENT_RETRIES:
                give_up_stage(get_settings(), getattr(exc, "job_id", job_id), getattr(exc, "stage", stage_name), exc)
                return
            # exponential backoff: 1, 2, 4, ... s (capped at 60 s); the stage went back to queued meanwhile
            raise self.retry(exc=exc, countdown=min(2 ** self.request.retries, 60), max_retries=MAX_TRANSIENT_RETRIES)
        if next_stage is not None:
            try:
                send_stage(ran_job, next_stage)
            except Exception as exc:  # the broker stayed down through every send retry: say so on the job
                give_up_stage(get_settings(), ran_job, next_stage, exc)
        else:
            _webhook(ran_job)

    run_stage.__name__ = f"run_{stage_name}"
    run_stage.__doc__ = f"Run the {stage_name!r} stage of one job."
    return app.task(
        bind=True,
        name=stage_task_name(stage_name),
        acks_late=True,
        reject_on_worker_lost=True,
        soft_time_limit=soft if settings.scheduler == "fair" else settings.soft_limit_s(stage_name),
        time_limit=hard if settings.scheduler == "fair" else settings.hard_limit_s(stage_name),
    )(run_stage)


def _webhook(job_id: str) -> None:
    """The job may have just ended: its webhook's first POST goes now (the sweeper retries what fails)."""
    try:
        webhooks.deliver(get_settings(), job_id)
    except Exception:  # a webhook must never fail the stage task (it is acknowledged, and the job has ended)
        log.exception("webhook of job %s not sent (the sweeper retries)", job_id)


STAGE_TASKS: dict[str, Task] = {stage.name: _make_stage_task(stage.name) for stage in STAGES}


def _broker_count(queue: str) -> int:
    """Messages waiting on ``queue`` in the broker (not those a worker holds)."""
    from kombu.exceptions import ChannelError

    with app.connection_for_read() as conn:
        try:
            return int(conn.default_channel.queue_declare(queue=queue, passive=True).message_count)
        except ChannelError:
            return 0  # Redis: a queue with no message has no key, and a passive declare refuses it


def _sweep(resume_worker: str | None, beat: tuple[str | None, list[str]] = (None, [])) -> None:
    """One sweep; ``resume_worker`` (only at start): this worker's name, whose old claims died with it."""
    settings = get_settings()
    try:
        name, queues = beat
        if name and queues:
            sweep.beat(settings, name, queues)
        for job_id, stage in requeue_orphans(settings, worker=resume_worker):
            log.warning("re-queueing stage %s of job %s (its worker is gone)", stage, job_id)
            send_stage(job_id, stage)
        for job_id, stage in sweep.lost_messages(settings, _broker_count):
            log.warning("re-sending stage %s of job %s (queued, and its message is not on the broker)", stage, job_id)
            send_stage(job_id, stage)
        for job_id in sweep.fail_unserved(settings):
            log.warning("job %s failed: no live worker serves its next stage's queue", job_id)
        store = make_store(settings)
        for job_id in retention.expire_due(settings, store):
            log.info("job %s expired (ended more than %s s ago): its artifacts are removed", job_id,
                     settings.job_retention_s)
        retention.remove_pending(settings, store)
        webhooks.deliver_due(settings)
    except Exception:  # the sweeper must outlive a database or broker hiccup
        log.exception("sweep failed")


_stop_sweeper = threading.Event()


def _consumed_queues(sender) -> list[str]:
    try:
        return sorted(sender.app.amqp.queues.consume_from)
    except AttributeError:
        return []


@worker_process_init.connect
def _import_torch_in_the_main_thread(**_kwargs) -> None:
    """A prefork child imports torch's compile stack (sympy, through ``use_deterministic_algorithms``) once, in its
    main thread, before any stage's lease thread exists. A full-suite run saw a child whose first stage died with
    "module 'sympy' has no attribute 'core'" inside that call, and every later stage of that child the same way."""
    from pipeline.stage import deterministic_torch

    try:
        with deterministic_torch():
            pass
    except Exception:  # the stage that needs torch will fail with its own error; the child must still start
        log.exception("importing torch at worker start failed")


@worker_ready.connect
def _on_worker_ready(sender=None, **_kwargs) -> None:
    """Resume what this worker's previous run left mid-stage, then keep sweeping: its beat, expired leases, lost
    messages, stages no live worker can run, jobs past their retention (``worker.retention``)."""
    hostname = getattr(sender, "hostname", None)
    queues = _consumed_queues(sender)
    _sweep(hostname, (hostname, queues))
    interval = sweep.sweep_interval_s(get_settings())

    def loop() -> None:
        while not _stop_sweeper.wait(interval):
            _sweep(None, (hostname, queues))

    threading.Thread(target=loop, name="orphan-sweeper", daemon=True).start()


@worker_shutdown.connect
def _on_worker_shutdown(**_kwargs) -> None:
    _stop_sweeper.set()
