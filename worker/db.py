"""Job records in SQL (SQLite embedded, PostgreSQL distributed): jobs, their stage runs, events and artifacts.

The schema is owned by the Alembic migrations in ``worker/migrations``; these models must match them (a test
compares the two).
"""

from __future__ import annotations

import datetime as dt
import os
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from functools import lru_cache
from typing import Any

from sqlalchemy import (
    JSON,
    BigInteger,
    Boolean,
    DateTime,
    Float,
    ForeignKey,
    Index,
    Integer,
    String,
    Text,
    UniqueConstraint,
    create_engine,
    event,
)
from sqlalchemy.engine import Engine
from sqlalchemy.orm import DeclarativeBase, Mapped, Session, mapped_column, sessionmaker

JOB_STATES = ("queued", "running", "succeeded", "failed", "canceled", "deleted", "expired")
GONE_STATES = frozenset({"deleted", "expired"})
"""The record is kept, the artifacts are removed (``worker.retention``): by ``DELETE /v1/jobs/{id}``, or by age."""
TERMINAL_STATES = frozenset({"succeeded", "failed", "canceled"}) | GONE_STATES
ENDED_STATES = ("succeeded", "failed", "canceled")
"""Ended with its artifacts still stored: what retention may expire."""
ACTIVE_STATES = ("queued", "running")
STAGE_STATES = ("pending", "queued", "running", "succeeded", "failed", "canceled")

# SQLite ids are INTEGER so they autoincrement; PostgreSQL gets BIGINT (events grow fast).
BigId = BigInteger().with_variant(Integer(), "sqlite")


def utcnow() -> dt.datetime:
    return dt.datetime.now(dt.timezone.utc)


def as_utc(value: dt.datetime | None) -> dt.datetime | None:
    """SQLite hands datetimes back without a zone; every stored one is UTC."""
    if value is None or value.tzinfo is not None:
        return value
    return value.replace(tzinfo=dt.timezone.utc)


class Base(DeclarativeBase):
    type_annotation_map = {dt.datetime: DateTime(timezone=True), dict[str, Any]: JSON}


class Job(Base):
    __tablename__ = "jobs"

    seq: Mapped[int] = mapped_column(BigId, primary_key=True, autoincrement=True)
    """Creation order: list cursors and queue positions use it."""
    id: Mapped[str] = mapped_column(String(32), unique=True)
    owner: Mapped[str] = mapped_column(String(64), index=True)
    """sha256 of the API key (keys themselves are never stored)."""
    idempotency_key: Mapped[str | None] = mapped_column(String(200))
    request_sha256: Mapped[str] = mapped_column(String(64))
    state: Mapped[str] = mapped_column(String(16), index=True)
    stage: Mapped[str | None] = mapped_column(String(64))
    progress: Mapped[float] = mapped_column(Float, default=0.0)
    stage_progress: Mapped[float] = mapped_column(Float, default=0.0)
    params: Mapped[dict[str, Any]] = mapped_column(JSON)
    plan: Mapped[list[str]] = mapped_column(JSON)
    preset: Mapped[str] = mapped_column(String(16), default="draft")
    """``params["preset"]``, and whether ``plan`` drapes: written once at submit, as columns because the scheduler
    reads them for every queued run on every submit (out of the JSON they were half of its select)."""
    drapes: Mapped[bool] = mapped_column(Boolean, default=False)
    error_code: Mapped[str | None] = mapped_column(String(64))
    error_message: Mapped[str | None] = mapped_column(Text)
    error_stage: Mapped[str | None] = mapped_column(String(64))
    created_at: Mapped[dt.datetime] = mapped_column(default=utcnow)
    updated_at: Mapped[dt.datetime] = mapped_column(default=utcnow)
    started_at: Mapped[dt.datetime | None] = mapped_column()
    finished_at: Mapped[dt.datetime | None] = mapped_column()
    removed_at: Mapped[dt.datetime | None] = mapped_column()
    """When a deleted or expired job's stored objects were all removed; None while that is still to do."""
    callback_url: Mapped[str | None] = mapped_column(String(2000))
    """Where the job's end is POSTed (``worker.webhooks``)."""
    webhook_done: Mapped[bool] = mapped_column(Boolean, default=False)
    """Its webhook was delivered or given up (or it has none to send yet): the sweeper's query skips it."""

    __table_args__ = (
        UniqueConstraint("owner", "idempotency_key", name="uq_jobs_owner_idempotency_key"),
        # every submit counts the key's active jobs: by (owner, state) a covering index holds the count, where by
        # owner alone it read every job the key ever made
        Index("ix_jobs_owner_state", "owner", "state"),
    )


class StageRun(Base):
    __tablename__ = "stage_runs"

    id: Mapped[int] = mapped_column(BigId, primary_key=True, autoincrement=True)
    job_id: Mapped[str] = mapped_column(ForeignKey("jobs.id", ondelete="CASCADE"))
    stage: Mapped[str] = mapped_column(String(64))
    position: Mapped[int] = mapped_column(Integer)
    queue: Mapped[str] = mapped_column(String(32))
    state: Mapped[str] = mapped_column(String(16))
    attempts: Mapped[int] = mapped_column(Integer, default=0)
    claim_token: Mapped[str | None] = mapped_column(String(32))
    worker: Mapped[str | None] = mapped_column(String(200))
    lease_expires_at: Mapped[dt.datetime | None] = mapped_column()
    queued_at: Mapped[dt.datetime | None] = mapped_column()
    started_at: Mapped[dt.datetime | None] = mapped_column()
    finished_at: Mapped[dt.datetime | None] = mapped_column()
    seconds: Mapped[float | None] = mapped_column(Float)

    __table_args__ = (
        UniqueConstraint("job_id", "stage", name="uq_stage_runs_job_stage"),
        # the scheduler reads one queue's queued runs (state first: most runs of a queue have ended), and each
        # key's last start on a queue within a day (worker.schedule)
        Index("ix_stage_runs_state_queue", "state", "queue"),
        Index("ix_stage_runs_queue_started_at", "queue", "started_at"),
    )


class JobEvent(Base):
    __tablename__ = "job_events"

    id: Mapped[int] = mapped_column(BigId, primary_key=True, autoincrement=True)
    """The SSE event id: increasing, so ``Last-Event-ID`` resumes after it."""
    job_id: Mapped[str] = mapped_column(ForeignKey("jobs.id", ondelete="CASCADE"))
    type: Mapped[str] = mapped_column(String(32))
    data: Mapped[dict[str, Any]] = mapped_column(JSON)
    created_at: Mapped[dt.datetime] = mapped_column(default=utcnow)

    __table_args__ = (Index("ix_job_events_job_id_id", "job_id", "id"),)


class Artifact(Base):
    __tablename__ = "artifacts"

    id: Mapped[int] = mapped_column(BigId, primary_key=True, autoincrement=True)
    job_id: Mapped[str] = mapped_column(ForeignKey("jobs.id", ondelete="CASCADE"))
    name: Mapped[str] = mapped_column(String(300))
    """``<stage>/<file>``: what ``/artifacts/{name}`` takes."""
    stage: Mapped[str] = mapped_column(String(64))
    file: Mapped[str] = mapped_column(String(255))
    key: Mapped[str] = mapped_column(String(400))
    size_bytes: Mapped[int] = mapped_column(BigInteger)
    sha256: Mapped[str] = mapped_column(String(64))
    content_type: Mapped[str] = mapped_column(String(100))
    preview: Mapped[bool] = mapped_column(Boolean, default=False)
    created_at: Mapped[dt.datetime] = mapped_column(default=utcnow)

    __table_args__ = (UniqueConstraint("job_id", "name", name="uq_artifacts_job_name"),)


class WebhookDelivery(Base):
    """One POST of a job's webhook: the delivery log on the job. A row is written before its POST, so two
    sweepers never send the same attempt (the unique constraint)."""

    __tablename__ = "webhook_deliveries"

    id: Mapped[int] = mapped_column(BigId, primary_key=True, autoincrement=True)
    job_id: Mapped[str] = mapped_column(ForeignKey("jobs.id", ondelete="CASCADE"))
    event: Mapped[str] = mapped_column(String(32))
    attempt: Mapped[int] = mapped_column(Integer)
    status_code: Mapped[int | None] = mapped_column(Integer)
    error: Mapped[str | None] = mapped_column(String(300))
    delivered: Mapped[bool] = mapped_column(Boolean, default=False)
    created_at: Mapped[dt.datetime] = mapped_column(default=utcnow)
    seconds: Mapped[float | None] = mapped_column(Float)

    __table_args__ = (UniqueConstraint("job_id", "event", "attempt", name="uq_webhook_deliveries_attempt"),)


class WorkerBeat(Base):
    """A live worker and the queues it serves, renewed by its sweeper: a stage whose queue nobody serves fails."""

    __tablename__ = "worker_beats"

    name: Mapped[str] = mapped_column(String(200), primary_key=True)
    queues: Mapped[str] = mapped_column(String(400))
    """Comma-separated queue names (``cpu,gpu``)."""
    plugins: Mapped[str] = mapped_column(String(400), default="")
    """Comma-separated plug-ins it can run (``guidance:diffusion``: its model folder is there), ``worker.plugins``."""
    seen_at: Mapped[dt.datetime] = mapped_column(default=utcnow)


_background_checkpoints: set[str] = set()
"""SQLite URLs whose write-ahead log this process copies back into the database from a thread of its own
(``worker.wal_checkpoint``): its connections to them never checkpoint inside a commit."""


def _sqlite_pragmas(url: str) -> Callable[[Any, Any], None]:
    def on_connect(dbapi_conn: Any, _record: Any) -> None:
        # API and worker are separate processes writing one file: WAL lets readers run beside the writer.
        cursor = dbapi_conn.cursor()
        cursor.execute("PRAGMA journal_mode=WAL")
        cursor.execute("PRAGMA synchronous=NORMAL")  # WAL + NORMAL: no fsync per commit, still crash-safe
        cursor.execute("PRAGMA busy_timeout=10000")
        cursor.execute("PRAGMA foreign_keys=ON")
        if url in _background_checkpoints:
            # the commit that crosses the log's 1000 pages would copy them back and fsync: 10-13 ms, one submit
            # in 80 (BENCHMARKS.md, Service)
            cursor.execute("PRAGMA wal_autocheckpoint=0")
        cursor.close()

    return on_connect


def checkpoint_in_background(url: str, enabled: bool = True) -> None:
    """Whether this process's connections to ``url`` leave checkpoints to a thread (``worker.wal_checkpoint``)
    instead of running one inside the commit that fills the log. Pooled connections are dropped so every
    connection from now on follows the choice."""
    if enabled:
        _background_checkpoints.add(url)
    else:
        _background_checkpoints.discard(url)
    engine = _engines.get(url)
    if engine is not None:
        engine.dispose()


_engines: dict[str, Engine] = {}


def get_engine(url: str) -> Engine:
    """One engine per database URL per process."""
    engine = _engines.get(url)
    if engine is None:
        if url.startswith("sqlite"):
            engine = create_engine(url, connect_args={"check_same_thread": False, "timeout": 10})
            event.listen(engine, "connect", _sqlite_pragmas(url))
        else:
            engine = create_engine(url, pool_pre_ping=True, pool_size=5, max_overflow=10)
        engine = _engines.setdefault(url, engine)
    return engine


def dispose_engine(url: str) -> None:
    """Close this process's pooled connections to ``url`` and forget its engine (before the database is dropped)."""
    engine = _engines.pop(url, None)
    if engine is not None:
        engine.dispose()


def _forget_parent_connections() -> None:
    """In a forked child (Celery's pool, a replacement child after a hard time limit): never use the parent's
    pooled connections, whose sockets the parent still uses; ``close=False`` leaves them open for the parent."""
    for engine in _engines.values():
        engine.dispose(close=False)


os.register_at_fork(after_in_child=_forget_parent_connections)


@lru_cache(maxsize=8)
def _session_factory(url: str) -> sessionmaker[Session]:
    return sessionmaker(bind=get_engine(url), expire_on_commit=False)


@contextmanager
def session_scope(url: str) -> Iterator[Session]:
    """A session that commits on success and rolls back on error."""
    session = _session_factory(url)()
    try:
        yield session
        session.commit()
    except BaseException:
        session.rollback()
        raise
    finally:
        session.close()
