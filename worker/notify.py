"""Live-progress fan-out: after an event is committed, wake the SSE streams following that job.

With ``redis_url`` set, a message goes to the job's pub/sub channel and every API process streaming the job reads
the new events at once. Without it, streams poll the database; nothing is published. The event itself always
lives in the database, so a stream that misses a wake-up loses nothing.
"""

from __future__ import annotations

from functools import lru_cache

from worker.settings import Settings


def job_channel(settings: Settings, job_id: str) -> str:
    return f"{settings.redis_key_prefix}job:{job_id}"


@lru_cache(maxsize=4)
def _redis_client(url: str):
    import redis

    return redis.Redis.from_url(url, socket_timeout=2, socket_connect_timeout=2)


def notify_job(settings: Settings, job_id: str, last_event_id: int) -> None:
    """Tell followers of ``job_id`` that events up to ``last_event_id`` are stored (best effort)."""
    if not settings.redis_url:
        return
    import redis

    try:
        _redis_client(settings.redis_url).publish(job_channel(settings, job_id), str(last_event_id))
    except redis.RedisError:
        pass  # followers fall back to their poll interval
