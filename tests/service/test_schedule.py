"""The fair order on real job records (SQLite and PostgreSQL): started jobs first, keys in turn, light lanes first.

One worker slot is played by hand: each step asks ``worker.schedule`` which queued stage to claim, claims it with
``jobs.claim_stage`` and finishes it with ``jobs.finish_stage`` (what a worker does around a stage), so the order
is the scheduler's, read back from the records. The broker's FIFO order of the same stage messages is played
beside it as the baseline the fair order must differ from.
"""

from __future__ import annotations

import datetime as dt
import uuid
from collections import deque

import pytest
from sqlalchemy import update

from pipeline.stage import JobParams
from tests.service.conftest import _pg_admin, make_settings
from worker import jobs, schedule
from worker.db import StageRun, session_scope, utcnow

AGING_S = 300.0


@pytest.fixture(params=["sqlite", "postgresql"])
def db_url(request, tmp_path):
    """A job database of this test alone: SQLite in a folder, or a fresh PostgreSQL database (dropped after)."""
    if request.param == "sqlite":
        yield make_settings({"data_dir": str(tmp_path / "data")}).resolved_database_url()
        return
    conn, admin_url = _pg_admin()
    name = f"gd_sched_{uuid.uuid4().hex[:10]}"
    with conn.cursor() as cur:
        cur.execute(f'CREATE DATABASE "{name}"')
    base = admin_url.rsplit("/", 1)[0].replace("postgresql://", "postgresql+psycopg2://")
    url = f"{base}/{name}"
    yield make_settings({"data_dir": str(tmp_path / "data"), "database_url": url}).resolved_database_url()
    from worker.db import get_engine

    get_engine(url).dispose()
    with conn.cursor() as cur:
        cur.execute(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')
    conn.close()


def _submit(url: str, owner: str, preset: str = "draft", **options) -> str:
    options = {"until": "template", **options}
    with session_scope(url) as session:
        job = jobs.create_job(session, owner=owner, idempotency_key=None,
                              params=JobParams(prompt="a red t-shirt", preset=preset,
                                               options={k: v for k, v in options.items() if v is not None}))
        return job.id


def _run(url: str, job_id: str, stage: str) -> str | None:
    """Claim and finish one stage as a worker would; returns the stage it queues next."""
    with session_scope(url) as session:
        claim = jobs.claim_stage(session, job_id, stage, worker="slot@test", lease_s=60)
        assert claim is not None, (job_id, stage)
    with session_scope(url) as session:
        return jobs.finish_stage(session, claim, seconds=1.0, files=[])


def _fair(url: str) -> list[tuple[str, str]]:
    """Every queued stage in the order one fair worker slot runs them, until nothing is queued."""
    order = []
    while True:
        with session_scope(url) as session:
            chosen = schedule.next_run(session, "cpu", lane_aging_s=AGING_S)
        if chosen is None:
            return order
        order.append(chosen)
        _run(url, *chosen)


def _fifo(url: str, messages: list[tuple[str, str]]) -> list[tuple[str, str]]:
    """The same, in the broker's order of the stage messages (the behaviour before the fair scheduler)."""
    queue, order = deque(messages), []
    while queue:
        job_id, stage = queue.popleft()
        order.append((job_id, stage))
        next_stage = _run(url, job_id, stage)
        if next_stage is not None:
            queue.append((job_id, next_stage))
    return order


def _finished_at(order: list[tuple[str, str]], job_id: str) -> int:
    return max(i for i, (j, _) in enumerate(order) if j == job_id)


def _started_at(order: list[tuple[str, str]], job_id: str) -> int:
    return min(i for i, (j, _) in enumerate(order) if j == job_id)


def test_started_jobs_finish_in_order_instead_of_all_together(db_url):
    ids = [_submit(db_url, "key-a") for _ in range(3)]
    order = _fair(db_url)
    assert order == [(j, s) for j in ids for s in ("parse", "template", "export")]

    baseline_ids = [_submit(db_url, "key-b") for _ in range(3)]
    fifo = _fifo(db_url, [(j, "parse") for j in baseline_ids])
    # FIFO: every job's parse, then every template, then every export: all three finish in the last three steps
    assert [s for _, s in fifo] == ["parse"] * 3 + ["template"] * 3 + ["export"] * 3


def test_keys_take_turns_so_many_jobs_of_one_key_do_not_starve_another(db_url):
    a_jobs = [_submit(db_url, "key-a") for _ in range(3)]
    b_job = _submit(db_url, "key-b")  # submitted last
    order = _fair(db_url)
    assert order[:6] == [(a_jobs[0], "parse"), (b_job, "parse"), (a_jobs[0], "template"), (b_job, "template"),
                         (a_jobs[0], "export"), (b_job, "export")]
    assert _finished_at(order, b_job) < _started_at(order, a_jobs[1])
    assert _finished_at(order, a_jobs[1]) < _started_at(order, a_jobs[2])  # within a key: one after the other


def test_drafts_are_not_held_behind_a_high_jobs_stages(db_url):
    high = _submit(db_url, "key-a", preset="high")
    assert _run(db_url, high, "parse") == "template"  # the high job is running; its long template is queued
    drafts = [_submit(db_url, "key-b") for _ in range(3)]
    order = _fair(db_url)
    assert order[:9] == [(j, s) for j in drafts for s in ("parse", "template", "export")]
    assert order[9:] == [(high, "template"), (high, "export")]


def test_a_heavy_stage_that_waited_long_enough_moves_up_a_lane(db_url):
    high = _submit(db_url, "key-a", preset="high")
    _run(db_url, high, "parse")
    with session_scope(db_url) as session:  # its template has waited two lanes' worth: now in the draft lane
        session.execute(update(StageRun).where(StageRun.job_id == high, StageRun.stage == "template")
                        .values(queued_at=utcnow() - dt.timedelta(seconds=2 * AGING_S + 1)))
    draft = _submit(db_url, "key-b")
    with session_scope(db_url) as session:
        assert schedule.next_run(session, "cpu", lane_aging_s=AGING_S) == (draft, "parse")  # key b never served
    _run(db_url, draft, "parse")
    with session_scope(db_url) as session:  # now key a's turn, and its aged stage is in the same lane
        assert schedule.next_run(session, "cpu", lane_aging_s=AGING_S) == (high, "template")


def test_drape_jobs_take_the_heavy_lane(db_url):
    drape = _submit(db_url, "key-a", drape=True, until=None)  # the drape stage runs only in a full plan
    _run(db_url, drape, "parse")
    draft = _submit(db_url, "key-a")
    with session_scope(db_url) as session:
        order = schedule.queue_order(session, "cpu", lane_aging_s=AGING_S)
    assert [(q.job_id, q.stage, q.lane) for q in order] == [(draft, "parse", 0), (drape, "template", 2)]
