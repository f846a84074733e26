"""The status read's fast path: a job's serialised public body, reused while the job record has not changed.

A client polling a running job reads the same body many times between two progress writes (the worker writes at
most every 0.2 s). Building it costs several ORM queries and a pydantic serialisation; checking that it is still
current costs one small indexed query of the job row (``owner``, ``state``, ``updated_at``). Every write that
changes what the body shows moves ``updated_at`` (``worker.jobs``: stage claims, progress, finishes, ends, a
re-queue, ``touch_job``), so a body cached at one ``updated_at`` is the body of every read that finds the same one.

Not cached (built on every read): a job with a queued stage (its queue position moves with other jobs), an ended
job with a callback URL (its webhook log grows after it ended), and a body with presigned URLs past half their
lifetime (the stated expiry must hold for the URL a client gets). Per API process; each read checks the database,
so processes never disagree and a write in one is seen by the next read in every other.
"""

from __future__ import annotations

import threading
import time
from collections import OrderedDict
from dataclasses import dataclass

import logging

from sqlalchemy import create_engine
from sqlalchemy.engine import Engine

log = logging.getLogger(__name__)

MAX_ENTRIES = 2048
"""Jobs whose body is kept (least recently read dropped first): about 3 KiB each."""
VERSION_POOL_SIZE = 4


def version_engine(db_url: str) -> Engine:
    """The version check's own small pool of autocommit connections, used through the DB-API cursor: an ORM
    session or a Core ``Connection`` costs about ten times the query itself here (~0.5 ms against ~50 us on
    SQLite), and with every read short and read-only nothing needs a reset when a connection goes back."""
    connect_args = {"check_same_thread": False, "timeout": 10} if db_url.startswith("sqlite") else {}
    return create_engine(db_url, isolation_level="AUTOCOMMIT", pool_reset_on_return=None, pool_size=VERSION_POOL_SIZE,
                         max_overflow=8, connect_args=connect_args)


@dataclass(frozen=True)
class CachedBody:
    owner: str
    updated_at: object
    """The row's ``updated_at`` as the database driver gives it (text on SQLite), compared for equality only."""
    body: bytes
    """The JSON of ``JobPublic``, as the route sends it."""
    fresh_until: float
    """``time.monotonic()`` after which it is rebuilt however current the record (presigned URLs age)."""


@dataclass(frozen=True)
class JobVersion:
    owner: str
    state: str
    updated_at: object


class JobBodyCache:
    """job id -> its last body; ``lookup`` answers a current one or None (then the caller builds and ``keep``s)."""

    def __init__(self, db_url: str, max_entries: int = MAX_ENTRIES) -> None:
        self.engine = version_engine(db_url)
        self.inline = self.engine.dialect.name == "sqlite"
        """Whether ``lookup`` may run on the event loop: on SQLite the version check reads a local file, and in
        WAL mode a reader does not wait for writers (~50 us, less than the thread-pool hop it saves); on a server
        database it is a network round trip, kept in the thread pool."""
        marker = "?" if self.engine.dialect.paramstyle == "qmark" else "%s"
        self._sql = f"SELECT owner, state, updated_at FROM jobs WHERE id = {marker}"
        self.max_entries = max_entries
        self._entries: OrderedDict[str, CachedBody] = OrderedDict()
        self._lock = threading.Lock()

    def version(self, job_id: str) -> JobVersion | None:
        """The job row's owner, state and ``updated_at`` (None: no such job, or the database failed: the caller
        then takes the full path, which reports the failure as every read does)."""
        try:
            conn = self.engine.raw_connection()
        except Exception:  # noqa: BLE001 - any driver error: no answer from the fast path
            return None
        try:
            cursor = conn.cursor()
            cursor.execute(self._sql, (job_id,))
            row = cursor.fetchone()
            cursor.close()
        except Exception:  # noqa: BLE001 - a dropped connection (a restarted database): never reuse it
            conn.invalidate()
            return None
        finally:
            conn.close()
        return None if row is None else JobVersion(*row)

    def lookup(self, job_id: str, owner: str) -> bytes | None:
        with self._lock:
            entry = self._entries.get(job_id)
        if entry is None or entry.owner != owner or time.monotonic() > entry.fresh_until:
            return None
        current = self.version(job_id)
        if current is None or current.owner != owner or current.updated_at != entry.updated_at:
            return None
        with self._lock:
            if job_id in self._entries:
                self._entries.move_to_end(job_id)
        return entry.body

    def keep(self, job_id: str, owner: str, updated_at: object, body: bytes, fresh_for_s: float) -> None:
        """Keep ``body``, built after ``version()`` answered ``updated_at`` (so a write between the two makes the
        body newer than its version, and the next read rebuilds it: never older)."""
        entry = CachedBody(owner=owner, updated_at=updated_at, body=body, fresh_until=time.monotonic() + fresh_for_s)
        with self._lock:
            self._entries[job_id] = entry
            self._entries.move_to_end(job_id)
            while len(self._entries) > self.max_entries:
                self._entries.popitem(last=False)

    def forget(self, job_id: str) -> None:
        with self._lock:
            self._entries.pop(job_id, None)
