"""Alembic migrations build exactly the schema the models describe, on SQLite and on PostgreSQL."""

from __future__ import annotations

import subprocess
import sys

from alembic.autogenerate import compare_metadata
from alembic.migration import MigrationContext
from sqlalchemy import inspect

from tests.service.servers import REPO
from worker.db import Base, get_engine
from worker.migrate import upgrade_database


def _diff(url: str) -> list:
    with get_engine(url).connect() as conn:
        return compare_metadata(MigrationContext.configure(conn), Base.metadata)


def test_sqlite_migration_matches_models(tmp_path):
    url = f"sqlite:///{tmp_path / 'jobs.sqlite3'}"
    upgrade_database(url)
    assert set(inspect(get_engine(url)).get_table_names()) >= {"jobs", "stage_runs", "job_events", "artifacts"}
    assert _diff(url) == []
    upgrade_database(url)  # a second run is a no-op


def test_postgres_migration_matches_models(pg_url):
    upgrade_database(pg_url)
    assert _diff(pg_url) == []


def test_migrate_command_reads_the_settings(tmp_path):
    env = {"GARMENTDREAMER_DATA_DIR": str(tmp_path / "d"), "PATH": "/usr/bin:/bin"}
    done = subprocess.run([sys.executable, "-m", "worker.migrate"], cwd=REPO, env=env, capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "d" / "jobs.sqlite3").is_file()
