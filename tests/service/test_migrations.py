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


def test_jobs_recorded_before_0006_get_their_preset_and_drape_flag(tmp_path):
    from alembic import command
    from sqlalchemy import text

    from worker.migrate import alembic_config

    url = f"sqlite:///{tmp_path / 'jobs.sqlite3'}"
    engine = get_engine(url)
    with engine.begin() as connection:
        config = alembic_config(url)
        config.attributes["connection"] = connection
        command.upgrade(config, "0005")
        for seq, (job_id, preset, plan) in enumerate([("a" * 32, "high", '["parse", "template", "drape"]'),
                                                     ("b" * 32, "standard", '["parse", "template"]')]):
            connection.execute(text(
                "INSERT INTO jobs (id, owner, request_sha256, state, progress, stage_progress, params, plan, "
                "created_at, updated_at, webhook_done) VALUES (:id, 'k', 'x', 'queued', 0, 0, :params, :plan, "
                "'2026-01-01 00:00:00', '2026-01-01 00:00:00', 0)"),
                {"id": job_id, "params": f'{{"preset": "{preset}", "prompt": "p", "seed": {seq}}}', "plan": plan})
    upgrade_database(url)
    with engine.connect() as connection:
        rows = connection.execute(text("SELECT id, preset, drapes FROM jobs ORDER BY id")).all()
    assert [(r[1], bool(r[2])) for r in rows] == [("high", True), ("standard", False)]


def test_the_active_job_count_reads_the_keys_active_jobs_not_its_history(tmp_path):
    """Every submit counts the key's active jobs: SQLite answers from the (owner, state) index alone, and the count
    is right with the key's finished jobs beside them."""
    from sqlalchemy import text

    from worker.db import session_scope
    from worker.jobs import _COUNT_ACTIVE, count_active

    url = f"sqlite:///{tmp_path / 'jobs.sqlite3'}"
    upgrade_database(url)
    with session_scope(url) as session:
        for seq, state in enumerate(["queued", "running", "succeeded", "failed", "queued"]):
            session.execute(text(
                "INSERT INTO jobs (id, owner, request_sha256, state, progress, stage_progress, params, plan, "
                "preset, drapes, created_at, updated_at, webhook_done) VALUES (:id, :owner, 'x', :state, 0, 0, "
                "'{}', '[]', 'draft', 0, '2026-01-01 00:00:00', '2026-01-01 00:00:00', 0)"),
                {"id": f"{seq:032d}", "owner": "other" if seq == 4 else "k", "state": state})
        session.commit()
        assert count_active(session, "k") == 2
        query = _COUNT_ACTIVE.params(owner="k").compile(session.get_bind(), compile_kwargs={"literal_binds": True})
        plan = session.execute(text(f"EXPLAIN QUERY PLAN {query}")).all()
    assert any("COVERING INDEX ix_jobs_owner_state" in row[-1] for row in plan), plan
