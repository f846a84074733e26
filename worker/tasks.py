"""The Celery tasks: one per pipeline stage, each taking only a job id, each sending the next stage when done.

Registered from ``pipeline.registry.STAGES`` in one loop (no import-order registration); the queue of each comes
from the routing table in ``worker.celery_config``.
"""

from __future__ import annotations

import logging
import threading

from celery import Task
from celery.signals import worker_ready, worker_shutdown

from pipeline.registry import STAGES
from worker.celery_app import app, stage_task_name
from worker.execute import StageExecution, TransientError, give_up_stage, requeue_orphans
from worker.settings import get_settings
from worker.store import make_store

log = logging.getLogger(__name__)

MAX_TRANSIENT_RETRIES = 6
SEND_RETRY_POLICY = {"max_retries": 10, "interval_start": 0.5, "interval_step": 1.0, "interval_max": 10.0}


def send_stage(job_id: str, stage: str) -> None:
    """Enqueue ``stage`` of ``job_id`` (its queue comes from the routing table); retried while the broker is down."""
    app.send_task(stage_task_name(stage), args=[job_id], retry=True, retry_policy=SEND_RETRY_POLICY)


def _make_stage_task(stage_name: str) -> Task:
    settings = get_settings()

    def run_stage(self: Task, job_id: str) -> None:
        execution = StageExecution(get_settings(), make_store(get_settings()), job_id, stage_name,
                                   worker=self.request.hostname or "worker")
        try:
            next_stage = execution.run()
        except TransientError as exc:
            if self.request.retries >= MAX_TRANSIENT_RETRIES:
                give_up_stage(get_settings(), job_id, stage_name, exc)
                return
            # exponential backoff: 1, 2, 4, ... s (capped at 60 s)
            raise self.retry(exc=exc, countdown=min(2 ** self.request.retries, 60), max_retries=MAX_TRANSIENT_RETRIES)
        if next_stage is not None:
            try:
                send_stage(job_id, next_stage)
            except Exception as exc:  # the broker stayed down through every send retry: say so on the job
                give_up_stage(get_settings(), job_id, next_stage, exc)

    run_stage.__name__ = f"run_{stage_name}"
    run_stage.__doc__ = f"Run the {stage_name!r} stage of one job."
    return app.task(
        bind=True,
        name=stage_task_name(stage_name),
        acks_late=True,
        reject_on_worker_lost=True,
        soft_time_limit=settings.soft_limit_s(stage_name),
        time_limit=settings.hard_limit_s(stage_name),
    )(run_stage)


STAGE_TASKS: dict[str, Task] = {stage.name: _make_stage_task(stage.name) for stage in STAGES}


def _sweep(worker_name: str | None) -> None:
    settings = get_settings()
    try:
        for job_id, stage in requeue_orphans(settings, worker=worker_name):
            log.warning("re-queueing stage %s of job %s (its worker is gone)", stage, job_id)
            send_stage(job_id, stage)
    except Exception:  # the sweeper must outlive a database hiccup
        log.exception("orphan sweep failed")


_stop_sweeper = threading.Event()


@worker_ready.connect
def _on_worker_ready(sender=None, **_kwargs) -> None:
    """Resume what this worker's previous run left mid-stage, then keep sweeping for expired leases."""
    hostname = getattr(sender, "hostname", None)
    _sweep(hostname)
    interval = max(get_settings().stage_lease_s / 2, 0.5)

    def loop() -> None:
        while not _stop_sweeper.wait(interval):
            _sweep(None)

    threading.Thread(target=loop, name="orphan-sweeper", daemon=True).start()


@worker_shutdown.connect
def _on_worker_shutdown(**_kwargs) -> None:
    _stop_sweeper.set()
