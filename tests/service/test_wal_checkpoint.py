"""The API's SQLite commits never copy the write-ahead log back themselves: a thread does (worker.wal_checkpoint).
Checked on the real file: the pragma on the API's connections, the log growing past SQLite's own 1000-page
trigger without a checkpoint, then copied back by the thread, and the commits' checkpoints given back on stop."""

from __future__ import annotations

import time

from fastapi.testclient import TestClient
from sqlalchemy import text

from api.main import create_app
from tests.service.conftest import LOCAL_CLIENT
from worker.db import checkpoint_in_background, get_engine
from worker.wal_checkpoint import WalCheckpointer, checkpoint, sqlite_path

PAGE_BYTES = 4096


def _autocheckpoint_pages(url: str) -> int:
    with get_engine(url).connect() as connection:
        return int(connection.execute(text("PRAGMA wal_autocheckpoint")).scalar())


def _fill_log(url: str, pages: int) -> None:
    """Commits that write about ``pages`` pages of the log (a scratch table, 1 KiB rows)."""
    with get_engine(url).begin() as connection:
        connection.execute(text("CREATE TABLE IF NOT EXISTS scratch (payload BLOB)"))
    for _ in range(pages // 10):
        with get_engine(url).begin() as connection:
            connection.execute(text("INSERT INTO scratch VALUES (randomblob(40960))"))


def test_sqlite_path_is_none_for_other_databases(tmp_path):
    assert sqlite_path(f"sqlite:///{tmp_path}/jobs.sqlite3") == tmp_path / "jobs.sqlite3"
    assert sqlite_path("sqlite://") is None
    assert sqlite_path("postgresql+psycopg2://postgres@127.0.0.1:5432/test") is None


def test_the_app_leaves_checkpoints_to_its_thread_while_it_runs(embedded_settings):
    url = embedded_settings.resolved_database_url()
    with TestClient(create_app(embedded_settings), client=LOCAL_CLIENT) as client:
        assert client.post("/v1/jobs", json={"prompt": "a red t-shirt"}).status_code == 202
        assert _autocheckpoint_pages(url) == 0
    assert _autocheckpoint_pages(url) == 1000  # stopped with the app: commits checkpoint again


def test_deferred_commits_let_the_log_grow_past_sqlites_trigger_until_a_checkpoint(embedded_settings):
    url = embedded_settings.resolved_database_url()
    path = sqlite_path(url)
    checkpoint_in_background(url)
    try:
        _fill_log(url, 1500)
        assert path.with_name(path.name + "-wal").stat().st_size > 1400 * PAGE_BYTES  # no commit copied it back
        busy, logged, copied = checkpoint(path)
        assert busy == 0 and logged >= 1400 and copied == logged
    finally:
        checkpoint_in_background(url, enabled=False)
    _fill_log(url, 1500)  # SQLite's own checkpoints again: the commit past 1000 pages restarts the log
    busy, logged, copied = checkpoint(path)
    assert logged < 1000 + 20


def test_the_thread_checkpoints_on_its_own(embedded_settings):
    url = embedded_settings.resolved_database_url()
    with TestClient(create_app(embedded_settings), client=LOCAL_CLIENT):
        pass  # the app made the database; this test runs its own checkpointer
    checkpointer = WalCheckpointer(url, interval_s=0.05)
    checkpointer.start()
    try:
        assert _autocheckpoint_pages(url) == 0
        _fill_log(url, 300)
        deadline = time.monotonic() + 10
        while checkpointer.checkpoints < 2 and time.monotonic() < deadline:
            time.sleep(0.05)
        assert checkpointer.checkpoints >= 2
        # everything the commits logged has been copied back by the thread
        busy, logged, copied = checkpoint(sqlite_path(url))
        assert busy == 0 and copied == logged
    finally:
        checkpointer.stop()
    assert _autocheckpoint_pages(url) == 1000
