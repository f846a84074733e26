"""Celery configuration and the one routing table; ``worker.celery_app`` builds the workers' app from it.

Importable by the API without torch and without side effects: the API builds its own app from its settings and
only ``send_task``s by name, so it never loads the stage code.
"""

from __future__ import annotations

from celery import Celery

from pipeline.registry import STAGES
from worker.settings import Settings

QUEUES = ("cpu", "gpu")
CHILD_START_TIMEOUT_S = 120.0
"""How long a pool child may take to start (``worker_proc_alive_timeout``; Celery's default is 4 s). A child imports
torch's compile stack at start (``worker.tasks``), which took over 4 s on a loaded machine: the fault campaign saw
the replacement of a SIGKILLed child killed for "Timed out waiting for UP message", then every one after it, and
the worker never ran a stage again."""


def stage_task_name(stage: str) -> str:
    return f"garmentdreamer.stage.{stage}"


def routing_table() -> dict[str, dict[str, str]]:
    """Task name -> queue, from each stage's ``queue``: the only place routing is decided."""
    return {stage_task_name(s.name): {"queue": s.queue} for s in STAGES}


def _broker_options(settings: Settings) -> dict:
    url = settings.resolved_broker_url()
    if url.startswith("filesystem"):
        folder = settings.broker_dir()
        for sub in ("queue", "processed", "control"):
            (folder / sub).mkdir(parents=True, exist_ok=True)
        return {
            "data_folder_in": str(folder / "queue"),
            "data_folder_out": str(folder / "queue"),
            "processed_folder": str(folder / "processed"),
            "control_folder": str(folder / "control"),
            "store_processed": False,
            # an idle worker looks for the next stage message this often (kombu's default, 1 s, idles up to a
            # second between two stages of a job)
            "polling_interval": 0.2,
        }
    if url.startswith(("redis", "rediss")):
        options: dict = {"visibility_timeout": settings.broker_visibility_timeout_s}
        if settings.broker_key_prefix:
            options["global_keyprefix"] = settings.broker_key_prefix
        return options
    return {}


def make_celery(settings: Settings) -> Celery:
    """A Celery app configured from ``settings`` (long tasks: late acks, one prefetched task per worker)."""
    app = Celery("garmentdreamer", broker=settings.resolved_broker_url(), include=["worker.tasks"])
    app.conf.update(
        task_serializer="json",
        accept_content=["json"],
        task_ignore_result=True,
        task_acks_late=True,
        task_reject_on_worker_lost=True,
        worker_prefetch_multiplier=1,
        task_routes=routing_table(),
        task_default_queue="cpu",
        task_create_missing_queues=True,
        broker_transport_options=_broker_options(settings),
        broker_connection_retry_on_startup=True,
        worker_hijack_root_logger=False,
        worker_proc_alive_timeout=CHILD_START_TIMEOUT_S,
    )
    return app
