"""Webhooks: a job that names a ``callback_url`` has its end POSTed there (``job.succeeded`` / ``job.failed`` /
``job.canceled``), signed, retried with a doubling wait, and logged on the job (``webhook_deliveries``).

Signature: ``GarmentDreamer-Signature: t=<unix seconds>,v1=<hex HMAC-SHA256 of "<t>.<body>">`` with the secret of
the job's API key (``webhook_secrets``). A receiver recomputes it over the raw body, compares in constant time and
refuses an old ``t`` (replays). ``GarmentDreamer-Delivery`` is the same for every attempt of one webhook, so a
receiver that got an attempt whose answer was lost can drop the repeat.

Deliveries are sent by whoever sees the job end (the worker after the stage that ended it, the API after a cancel or
a delete) and by the workers' sweepers, which retry what is due. Only http(s) URLs; loopback, private, link-local
and other non-global addresses are refused unless ``webhook_allow_private`` is set, at submit and again before each
POST (a name may resolve elsewhere later). Redirects are not followed.
"""

from __future__ import annotations

import datetime as dt
import hashlib
import hmac
import ipaddress
import json
import logging
import socket
import time
from typing import Any
from urllib.parse import urlsplit

from sqlalchemy import select, update
from sqlalchemy.exc import IntegrityError

from pipeline.errors import InvalidInput
from worker import jobs, outputs
from worker.db import TERMINAL_STATES, Job, WebhookDelivery, as_utc, session_scope, utcnow
from worker.settings import Settings

log = logging.getLogger(__name__)

MAX_URL_CHARS = 2000
SWEEP_BATCH = 50
ANONYMOUS_KEY = "anonymous"
"""The ``webhook_secrets`` entry of the keyless mode's jobs."""
EVENT_OF_ERROR = {"canceled": "job.canceled"}


def secret_for(settings: Settings, owner: str) -> str | None:
    """The signing secret of the key whose sha256 is ``owner``; None: that key has none."""
    for key, secret in settings.webhook_secrets.items():
        if (owner == jobs.owner_of(None) and key == ANONYMOUS_KEY) or jobs.owner_of(key) == owner:
            return secret or None
    return None


def _addresses(host: str) -> list[ipaddress.IPv4Address | ipaddress.IPv6Address]:
    try:
        return [ipaddress.ip_address(host)]
    except ValueError:
        pass
    try:
        infos = socket.getaddrinfo(host, None, proto=socket.IPPROTO_TCP)
    except (socket.gaierror, UnicodeError):
        return []
    return [ipaddress.ip_address(info[4][0].split("%")[0]) for info in infos]


def _form_problem(url: str) -> str | None:
    """What is wrong with the URL itself (no lookup)."""
    if len(url) > MAX_URL_CHARS:
        return f"expected at most {MAX_URL_CHARS} characters, got {len(url)}"
    try:
        parts = urlsplit(url)
        parts.port  # noqa: B018 - raises on a port that is not a number
    except ValueError:
        return "expected an http(s) URL"
    if parts.scheme not in ("http", "https") or not parts.hostname:
        return f"expected an http:// or https:// URL with a host, got {url[:100]!r}"
    if parts.username or parts.password:
        return "expected no user name or password in the URL (requests are signed instead)"
    return None


def _address_problem(url: str, allow_private: bool) -> str | None:
    """What is wrong with where the URL's host resolves to now."""
    host = urlsplit(url).hostname or ""
    addresses = _addresses(host)
    if not addresses:
        return f"host {host!r} does not resolve"
    if not allow_private and any(not a.is_global for a in addresses):
        return (f"host {host!r} is a loopback, private or link-local address; webhooks go to public addresses "
                "only (GARMENTDREAMER_WEBHOOK_ALLOW_PRIVATE allows others)")
    return None


def url_problem(url: str, allow_private: bool) -> str | None:
    """Why ``url`` may not receive webhooks, or None."""
    return _form_problem(url) or _address_problem(url, allow_private)


def check_callback(settings: Settings, owner: str, url: str) -> str:
    """Submit's check of ``callback_url`` (422 naming it); the host is looked up last, once all else is right."""
    problem = _form_problem(url)
    if problem is None and secret_for(settings, owner) is None:
        problem = "this API key has no webhook secret (GARMENTDREAMER_WEBHOOK_SECRETS)"
    problem = problem or _address_problem(url, settings.webhook_allow_private)
    if problem is not None:
        raise InvalidInput(f"callback_url: {problem}", field="callback_url")
    return url


def ending_event(job: Job) -> str:
    """The webhook type of how the job ended (a deleted or expired one: how it had ended before)."""
    if job.state in ("succeeded", "failed", "canceled"):
        return f"job.{job.state}"
    if job.error_code is None:
        return "job.succeeded"
    return EVENT_OF_ERROR.get(job.error_code, "job.failed")


def payload(session, job: Job, event: str) -> dict[str, Any]:
    """What is POSTed: the event, and the job as it ended with its main outputs (download paths of this API)."""
    found = outputs.main_outputs(jobs.artifacts_of(session, job.id))
    return {
        "type": event,
        "created_at": (as_utc(job.finished_at) or utcnow()).isoformat(),
        "job": {
            "id": job.id, "state": job.state, "stage": job.stage, "error": jobs.error_of(job),
            "prompt": job.params.get("prompt"), "created_at": as_utc(job.created_at).isoformat(),
            "finished_at": as_utc(job.finished_at).isoformat() if job.finished_at else None,
            "outputs": [{"name": a.name, "kind": kind, "size": a.size_bytes, "sha256": a.sha256,
                         "url": f"/v1/jobs/{job.id}/artifacts/{a.name}"} for kind, a in found],
        },
    }


def signature(secret: str, timestamp: int, body: bytes) -> str:
    """``t=<timestamp>,v1=<hex HMAC-SHA256 over "<timestamp>.<body>">``."""
    mac = hmac.new(secret.encode(), f"{timestamp}.".encode() + body, hashlib.sha256).hexdigest()
    return f"t={timestamp},v1={mac}"


def _next_attempt(settings: Settings, rows: list[WebhookDelivery], now: dt.datetime) -> int | None:
    """The attempt number to send now, or None (delivered, given up, or its wait has not passed)."""
    if any(row.delivered for row in rows) or len(rows) >= settings.webhook_max_attempts:
        return None
    if not rows:
        return 1
    wait_s = settings.webhook_retry_s * 2 ** (len(rows) - 1)
    if as_utc(rows[-1].created_at) + dt.timedelta(seconds=wait_s) > now:
        return None
    return len(rows) + 1


def _claim(settings: Settings, job_id: str) -> tuple[WebhookDelivery, bytes, str, str] | None:
    """Write the row of the next due attempt (it is ours if the insert wins); with its body, secret and URL."""
    now = utcnow()
    with session_scope(settings.resolved_database_url()) as session:
        job = jobs.job_by_id(session, job_id)
        if job is None or not job.callback_url or job.webhook_done or job.state not in TERMINAL_STATES:
            return None
        event = ending_event(job)
        rows = list(session.scalars(select(WebhookDelivery).where(
            WebhookDelivery.job_id == job_id, WebhookDelivery.event == event).order_by(WebhookDelivery.attempt)))
        attempt = _next_attempt(settings, rows, now)
        if attempt is None:
            if any(r.delivered for r in rows) or len(rows) >= settings.webhook_max_attempts:
                job.webhook_done = True
            return None
        secret = secret_for(settings, job.owner)
        body = json.dumps(payload(session, job, event), sort_keys=True, separators=(",", ":")).encode()
        row = WebhookDelivery(job_id=job_id, event=event, attempt=attempt, created_at=now)
        session.add(row)
        try:
            session.flush()
        except IntegrityError:
            session.rollback()  # another sweeper sends this attempt
            return None
        return row, body, secret or "", job.callback_url


def _post(settings: Settings, row: WebhookDelivery, url: str, body: bytes,
          secret: str) -> tuple[int | None, str | None]:
    """One POST: (the receiver's status or None, why it failed or None)."""
    host = urlsplit(url).hostname or ""
    problem = url_problem(url, settings.webhook_allow_private)
    if problem is not None:
        return None, f"refused: {problem}"[:300]
    if not secret:
        return None, "refused: the job's API key has no webhook secret any more"
    import httpx

    headers = {
        "Content-Type": "application/json",
        "User-Agent": "GarmentDreamer-Webhook/1",
        "GarmentDreamer-Event": row.event,
        "GarmentDreamer-Delivery": f"{row.job_id}.{row.event}",
        "GarmentDreamer-Attempt": str(row.attempt),
        "GarmentDreamer-Signature": signature(secret, int(time.time()), body),
    }
    try:
        answer = httpx.post(url, content=body, headers=headers, timeout=settings.webhook_timeout_s,
                            follow_redirects=False)
    except httpx.HTTPError as exc:
        return None, f"{type(exc).__name__} talking to {host}"[:300]  # no exception text: it can be long
    if 200 <= answer.status_code < 300:
        return answer.status_code, None
    return answer.status_code, f"answered {answer.status_code}"


def deliver(settings: Settings, job_id: str) -> bool | None:
    """Send the job's webhook if an attempt is due now; True delivered, False failed, None nothing sent."""
    claimed = _claim(settings, job_id)
    if claimed is None:
        return None
    row, body, secret, url = claimed
    started = time.monotonic()
    status, error = _post(settings, row, url, body, secret)
    delivered = error is None
    with session_scope(settings.resolved_database_url()) as session:
        session.execute(update(WebhookDelivery).where(WebhookDelivery.id == row.id).values(
            status_code=status, error=error, delivered=delivered, seconds=round(time.monotonic() - started, 4)))
        if delivered or row.attempt >= settings.webhook_max_attempts:
            session.execute(update(Job).where(Job.id == job_id).values(webhook_done=True))
    if not delivered:
        log.warning("webhook %s of job %s, attempt %d: %s", row.event, job_id, row.attempt, error)
    return delivered


def deliver_due(settings: Settings) -> list[str]:
    """The sweeper's pass: every ended job with a webhook still to send; returns the jobs it delivered for."""
    with session_scope(settings.resolved_database_url()) as session:
        pending = list(session.scalars(
            select(Job.id).where(Job.callback_url.is_not(None), Job.webhook_done.is_(False),
                                 Job.state.in_(TERMINAL_STATES)).order_by(Job.seq).limit(SWEEP_BATCH)))
    return [job_id for job_id in pending if deliver(settings, job_id)]


def deliveries_of(session, job_id: str) -> list[WebhookDelivery]:
    return list(session.scalars(select(WebhookDelivery).where(WebhookDelivery.job_id == job_id)
                                .order_by(WebhookDelivery.id)))
