"""The workers' Celery app (``celery -A worker.celery_app:app worker``), from this process's settings.

Tasks live in ``worker.tasks`` (one per stage); configuration and routing in ``worker.celery_config``.
"""

from __future__ import annotations

from worker.celery_config import make_celery, stage_task_name
from worker.settings import get_settings

app = make_celery(get_settings())

__all__ = ["app", "stage_task_name"]
