"""Copy a SQLite job database's write-ahead log back into the database file from a thread, off the commit path.

SQLite in WAL mode checkpoints inside whichever commit makes the log pass 1000 pages; with ``synchronous=NORMAL``
that commit then fsyncs the log and the database: 10-13 ms on this machine, once in about 80 submits, the whole of
the API's submit p99 (BENCHMARKS.md, Service). The API turns that off for its own connections
(``worker.db.checkpoint_in_background``) and runs this thread instead: a PASSIVE checkpoint never waits for a
reader or a writer, and the sqlite3 module releases the GIL while it copies, so requests go on meanwhile. Workers
keep SQLite's own checkpoints: a stage's commit is not waited on by a client.
"""

from __future__ import annotations

import logging
import sqlite3
import threading
from pathlib import Path

from sqlalchemy.engine import make_url

from worker.db import checkpoint_in_background

log = logging.getLogger(__name__)

CHECKPOINT_INTERVAL_S = 1.0


def sqlite_path(url: str) -> Path | None:
    """The database file of a SQLite URL; None for any other database (or SQLite in memory)."""
    parsed = make_url(url)
    if not parsed.drivername.startswith("sqlite") or parsed.database in (None, "", ":memory:"):
        return None
    return Path(parsed.database)


def checkpoint(path: Path) -> tuple[int, int, int]:
    """One PASSIVE checkpoint: (1 if it could not finish, pages in the log, pages copied back)."""
    connection = sqlite3.connect(f"file:{path}?mode=rw", uri=True, timeout=10)  # never creates the file
    try:
        busy, logged, copied = connection.execute("PRAGMA wal_checkpoint(PASSIVE)").fetchone()
        return int(busy), int(logged), int(copied)
    finally:
        connection.close()


class WalCheckpointer:
    """A daemon thread that checkpoints ``url``'s log every ``interval_s`` while this process's connections to it
    leave checkpoints alone; ``stop`` runs a last one and gives the commits their own checkpoints back."""

    def __init__(self, url: str, interval_s: float = CHECKPOINT_INTERVAL_S) -> None:
        self.url = url
        self.path = sqlite_path(url)
        self.interval_s = interval_s
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.checkpoints = 0

    def start(self) -> None:
        if self.path is None or self._thread is not None:
            return
        checkpoint_in_background(self.url)
        self._thread = threading.Thread(target=self._run, name="wal-checkpoint", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        if self._thread is None:
            return
        self._stop.set()
        self._thread.join(timeout=30)
        self._thread = None
        checkpoint_in_background(self.url, enabled=False)
        self._checkpoint_logged()

    def _run(self) -> None:
        while not self._stop.wait(self.interval_s):
            self._checkpoint_logged()

    def _checkpoint_logged(self) -> None:
        try:
            checkpoint(self.path)
            self.checkpoints += 1
        except sqlite3.Error:
            # a busy or vanished file: the next round, or the commits' own checkpoints after stop, catch up
            log.warning("WAL checkpoint of %s failed", self.path, exc_info=True)
