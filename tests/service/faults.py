"""Tools of the fault campaign (tests/service/test_fault_campaign.py): a gate that holds a stage short of storing its
outputs, the worker's pool children, the job's events and a check of every stored object against its record.

The gate is a row lock on the stage's ``stage_runs`` row in PostgreSQL. Progress and preview writes do not touch
that row, but the attempt's last lease check before its uploads (``renew_lease``) and its finish do, so a gated
stage runs to its end, stores its previews, and waits there: a kill after its first preview always lands mid-stage,
however fast the stage is (the drape stage's preview is its last step, a few milliseconds before its uploads).
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import signal
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path

import psutil
from sqlalchemy import create_engine, text
from sqlalchemy.exc import DBAPIError

from tests.service.servers import free_port, wait_for
from worker import jobs
from worker.db import session_scope
from worker.settings import Settings
from worker.store import make_store


class StageGate:
    """Holds ``stage``'s run row of ``job_id`` locked (``SELECT ... FOR UPDATE``) until ``release()``."""

    def __init__(self, db_url: str, job_id: str, stage: str) -> None:
        self.engine = create_engine(db_url, poolclass=None)
        self.conn = self.engine.connect()
        self.tx = self.conn.begin()
        row = self.conn.execute(text("SELECT state, attempts FROM stage_runs WHERE job_id = :job AND stage = :stage "
                                     "FOR UPDATE"), {"job": job_id, "stage": stage}).one()
        self.state, self.attempts = row.state, row.attempts
        """What the row said once locked: the gate is useful only on a running stage."""

    def release(self) -> None:
        try:
            if self.tx.is_active:
                self.tx.rollback()
            self.conn.close()
        except DBAPIError:
            pass  # the server was restarted under the gate: its connection, and the lock with it, are gone
        self.engine.dispose()


@contextlib.contextmanager
def gated(db_url: str, job_id: str, stage: str) -> Iterator[StageGate]:
    gate = StageGate(db_url, job_id, stage)
    try:
        yield gate
    finally:
        gate.release()


def pool_children(worker_pid: int) -> list[int]:
    """The Celery main process's pool children (their pids)."""
    return [child.pid for child in psutil.Process(worker_pid).children(recursive=False)]


def kill_pool_child(worker_pid: int) -> int:
    """SIGKILL the worker's one pool child (``-c 1``), as the kernel's OOM killer would; returns its pid."""
    children = pool_children(worker_pid)
    assert len(children) == 1, f"expected one pool child of {worker_pid}, found {children}"
    os.kill(children[0], signal.SIGKILL)
    wait_for(lambda: not psutil.pid_exists(children[0]) or psutil.Process(children[0]).status() == "zombie",
             10, 0.02, "pool child gone")
    return children[0]


def events(settings: Settings, job_id: str) -> list[dict]:
    """The job's events as stored (what the SSE stream replays), oldest first."""
    with session_scope(settings.resolved_database_url()) as session:
        return [dict(event.data) for event in jobs.events_after(session, job_id, 0, limit=100000)]


def wait_event(settings: Settings, job_id: str, what: str, timeout_s: float, **match) -> dict:
    """The first stored event of type ``what`` whose data has every ``match`` item."""
    def found():
        for event in events(settings, job_id):
            if event["type"] == what and all(event.get(k) == v for k, v in match.items()):
                return event
        with session_scope(settings.resolved_database_url()) as session:
            job = jobs.job_by_id(session, job_id)
            if job.state in ("failed", "canceled"):
                raise AssertionError(f"job {job.state} while waiting for {what} {match}: {jobs.error_of(job)}")
        return None

    return wait_for(found, timeout_s, 0.05, f"event {what} {match}")


def stored_mismatches(settings: Settings, job_id: str) -> dict[str, str]:
    """Each recorded artifact whose bytes, read back from the store, do not hash to its record (name -> why)."""
    store = make_store(settings)
    with session_scope(settings.resolved_database_url()) as session:
        rows = [(a.name, a.key, a.sha256, a.size_bytes) for a in jobs.artifacts_of(session, job_id)]
    bad = {}
    for name, key, sha256, size in rows:
        body = b"".join(store.iter_bytes(key))
        if hashlib.sha256(body).hexdigest() != sha256 or len(body) != size:
            bad[name] = f"{len(body)} bytes, sha256 {hashlib.sha256(body).hexdigest()[:12]}; recorded {size}, " \
                        f"{sha256[:12]}"
    return bad


def recorded_artifacts(settings: Settings, job_id: str) -> list[tuple[str, str]]:
    with session_scope(settings.resolved_database_url()) as session:
        return [(a.name, a.key) for a in jobs.artifacts_of(session, job_id)]


class PrivateRedis:
    """A redis-server of the test's own on a free port, no persistence (a restart loses everything it held)."""

    def __init__(self, folder: Path) -> None:
        self.folder, self.port = folder, free_port()
        self.url = f"redis://127.0.0.1:{self.port}/0"
        self.process: subprocess.Popen | None = None

    def start(self) -> "PrivateRedis":
        import redis

        self.folder.mkdir(parents=True, exist_ok=True)
        log = (self.folder / "redis.log").open("ab")
        self.process = subprocess.Popen(
            ["redis-server", "--port", str(self.port), "--bind", "127.0.0.1", "--save", "", "--appendonly", "no",
             "--dir", str(self.folder)], stdout=log, stderr=subprocess.STDOUT, start_new_session=True)

        def up() -> bool:
            try:
                return bool(redis.Redis(port=self.port, socket_timeout=0.5).ping())
            except redis.RedisError:
                return False

        wait_for(up, 20, 0.05, "private redis up")
        return self

    def stop(self) -> None:
        if self.process is not None and self.process.poll() is None:
            self.process.kill()  # what a crash does: nothing saved
            self.process.wait()

    def restart(self, down_s: float = 1.0) -> None:
        self.stop()
        time.sleep(down_s)
        self.start()


class PrivatePostgres:
    """A PostgreSQL cluster of the test's own (initdb + pg_ctl in a temporary folder, on a free port).

    PostgreSQL refuses to run as root, so as root the cluster belongs to the ``postgres`` user (runuser)."""

    def __init__(self, folder: Path) -> None:
        self.folder, self.port = folder, free_port()
        self.data = folder / "pgdata"
        self.url = f"postgresql+psycopg2://postgres@127.0.0.1:{self.port}/postgres"
        self.bin = _postgres_bin()

    def _as_owner(self, *args: str) -> list[str]:
        return ["runuser", "-u", "postgres", "--", *args] if os.geteuid() == 0 else list(args)

    def init(self) -> "PrivatePostgres":
        self.folder.mkdir(parents=True, exist_ok=True)
        if os.geteuid() == 0:
            os.chmod(self.folder, 0o777)
            for parent in self.folder.parents:  # the postgres user must reach the folder
                if parent == Path("/"):
                    break
                os.chmod(parent, os.stat(parent).st_mode | 0o011)
        subprocess.run(self._as_owner(str(self.bin / "initdb"), "-D", str(self.data), "-U", "postgres",
                                      "--auth=trust", "-E", "UTF8"),
                       check=True, capture_output=True)
        return self

    def start(self) -> None:
        subprocess.run(self._as_owner(str(self.bin / "pg_ctl"), "-D", str(self.data), "-w", "-t", "30",
                                      "-l", str(self.folder / "pg.log"),
                                      "-o", f"-p {self.port} -k {self.folder} -c listen_addresses=127.0.0.1 "
                                            "-c fsync=off", "start"),
                       check=True, capture_output=True)

    def stop(self, mode: str = "immediate") -> None:
        """``immediate``: as a crash would (no checkpoint; every connection cut)."""
        subprocess.run(self._as_owner(str(self.bin / "pg_ctl"), "-D", str(self.data), "-m", mode, "-w", "stop"),
                       check=False, capture_output=True)

    def restart(self, down_s: float = 1.0) -> None:
        self.stop()
        time.sleep(down_s)
        self.start()


def _postgres_bin() -> Path:
    found = sorted(Path("/usr/lib/postgresql").glob("*/bin/initdb"))
    if not found:
        raise FileNotFoundError("no /usr/lib/postgresql/*/bin/initdb (install postgresql)")
    return found[-1].parent
