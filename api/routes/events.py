"""``GET /v1/jobs/{id}/events``: the job's events as Server-Sent Events; the stream ends when the job ends.

Each SSE message has ``id:`` (increasing; send it back as ``Last-Event-ID`` to resume), ``event:`` (the type) and
``data:`` (a JSON object that repeats ``type``, ``id`` and ``job_id``). Payloads, by type:

- ``state``: ``state`` (queued | running | succeeded | failed | canceled | deleted | expired), ``stage``,
  ``progress``, ``error`` (``{code, message, stage}`` or null). The first event of every job, and the last one:
  after a terminal state the server closes the stream; a reconnect after the end answers 204 (so EventSource stops
  retrying). A job deleted or expired after its end adds one more state event (a running one: canceled, deleted).
- ``stage_started``: ``stage``, ``attempt`` (2+ when a stage is re-run after its worker died), ``progress``.
- ``progress``: ``stage``, ``stage_progress`` (0..1 within the stage), ``progress`` (0..1 overall), ``message``.
- ``preview``: ``stage``, ``artifact`` (a name for ``/v1/jobs/{id}/artifacts/{artifact}``), ``file``, ``progress``.
- ``stage_finished``: ``stage``, ``seconds``, ``files`` (file names; artifacts are ``<stage>/<file>``), ``progress``.
- ``waiting``: ``stage``, ``queue``, ``position``, ``ahead``, ``eta_s`` (as the job's ``waiting``), ``progress``:
  the job's next stage is queued behind others. Not stored and sent without ``id:`` (a replay cannot bring back a
  stale position): at the start of a stream and whenever the number ahead or the estimate moves.
"""

from __future__ import annotations

import asyncio
import json
import time
from collections.abc import AsyncIterator
from typing import Annotated

from fastapi import APIRouter, Header, Query, Request, Response
from sse_starlette import EventSourceResponse
from starlette.concurrency import run_in_threadpool

from api.deps import OwnerDep, SettingsDep
from api.openapi import CALLER_ERRORS, EVENT_STREAM_RESPONSE, error_responses
from api.routes.jobs import owned_job_or_404
from worker import jobs, queue_rank
from worker.db import TERMINAL_STATES, session_scope
from worker.notify import job_channel
from worker.settings import Settings

router = APIRouter(prefix="/v1/jobs", tags=["events"])

POLL_S = 0.25
PING_S = 15
WAITING_CHECK_S = 1.0
WAITING_ETA_STEP = (5.0, 0.15)
"""A waiting event is re-sent when the estimate moved by more than 5 s and 15 % (or the number ahead changed)."""


def _read(settings: Settings, job_id: str, after_id: int) -> tuple[str, list[tuple[int, str, dict]]]:
    """The job's state, then its events after ``after_id`` (in that order: a terminal state's event is never missed)."""
    with session_scope(settings.resolved_database_url()) as session:
        job = jobs.job_by_id(session, job_id)
        state = job.state if job else "canceled"
        rows = jobs.events_after(session, job_id, after_id)
        return state, [(row.id, row.type, {**row.data, "id": row.id}) for row in rows]


def _waiting(settings: Settings, job_id: str) -> dict | None:
    """The job's waiting payload, or None while its stage runs (or it ended)."""
    with session_scope(settings.resolved_database_url()) as session:
        job = jobs.job_by_id(session, job_id)
        waiting = queue_rank.waiting_of(session, job, lane_aging_s=settings.lane_aging_s) if job else None
        if waiting is None:
            return None
        return {"type": "waiting", "job_id": job_id, **waiting.__dict__, "progress": round(job.progress, 4)}


def _moved(before: dict | None, now: dict | None) -> bool:
    if before is None or now is None:
        return now is not None
    if (before["stage"], before["ahead"]) != (now["stage"], now["ahead"]):
        return True
    change = abs(now["eta_s"] - before["eta_s"])
    return change > WAITING_ETA_STEP[0] and change > WAITING_ETA_STEP[1] * before["eta_s"]


class _Wakeup:
    """Waits for the next event: a Redis pub/sub message when fan-out is on, otherwise a short poll."""

    def __init__(self, settings: Settings, job_id: str) -> None:
        self.settings, self.job_id = settings, job_id
        self.pubsub = None

    async def __aenter__(self) -> "_Wakeup":
        if self.settings.redis_url:
            import redis.asyncio as aioredis

            try:
                self.client = aioredis.Redis.from_url(self.settings.redis_url)
                self.pubsub = self.client.pubsub()
                await self.pubsub.subscribe(job_channel(self.settings, self.job_id))
            except Exception:  # no Redis: fall back to polling rather than failing the stream
                self.pubsub = None
        return self

    async def wait(self) -> None:
        if self.pubsub is None:
            await asyncio.sleep(POLL_S)
            return
        try:
            await self.pubsub.get_message(ignore_subscribe_messages=True, timeout=1.0)
        except Exception:
            self.pubsub = None
            await asyncio.sleep(POLL_S)

    async def __aexit__(self, *exc) -> None:
        if self.pubsub is not None:
            try:
                await self.pubsub.aclose()
                await self.client.aclose()
            except Exception:
                pass


async def _stream(settings: Settings, job_id: str, after_id: int) -> AsyncIterator[dict]:
    sent_waiting: dict | None = None
    check_at = 0.0
    async with _Wakeup(settings, job_id) as wakeup:
        while True:
            state, rows = await run_in_threadpool(_read, settings, job_id, after_id)
            for event_id, event_type, data in rows:
                after_id = event_id
                yield {"id": str(event_id), "event": event_type, "data": json.dumps(data)}
            if state in TERMINAL_STATES and not rows:
                return
            if state not in TERMINAL_STATES and time.monotonic() >= check_at:
                check_at = time.monotonic() + WAITING_CHECK_S
                waiting = await run_in_threadpool(_waiting, settings, job_id)
                if _moved(sent_waiting, waiting):
                    yield {"event": "waiting", "data": json.dumps(waiting)}
                    sent_waiting = waiting
                elif waiting is None:
                    sent_waiting = None
            if not rows:
                await wakeup.wait()


@router.get("/{job_id}/events", response_class=EventSourceResponse,
            responses={**EVENT_STREAM_RESPONSE, **error_responses(404, 422, *CALLER_ERRORS)})
def job_events(
    job_id: str,
    request: Request,
    owner: OwnerDep,
    settings: SettingsDep,
    last_event_id: Annotated[str | None, Header()] = None,
    after: Annotated[int | None, Query(ge=0, description="same as Last-Event-ID")] = None,
):
    """Live events of one job (state, stage start/finish, progress, previews); replays after ``Last-Event-ID``."""
    with session_scope(settings.resolved_database_url()) as session:
        job = owned_job_or_404(session, job_id, owner)
        start = after if after is not None else _event_id(last_event_id)
        if job.state in TERMINAL_STATES and not jobs.events_after(session, job_id, start, limit=1):
            return Response(status_code=204)
    return EventSourceResponse(_stream(settings, job_id, start), ping=PING_S)


def _event_id(header: str | None) -> int:
    try:
        return max(int(header), 0) if header else 0
    except ValueError:
        return 0
