"""A queued run's rank from counts (``worker.queue_rank``) is its index in the full order (``schedule.queue_order``).

Random queues on real job records (SQLite and PostgreSQL): several keys, all three presets and drape jobs, jobs
that have started (a later stage queued), heavy stages that waited one or two lanes' worth, keys served at
different times. For every queued run the rank must give the same number of runs ahead, and the same stages of the
same presets ahead (what the wait is summed from), as the position of that run in ``queue_order``.
"""

from __future__ import annotations

import datetime as dt
import random
from collections import Counter

import pytest
from sqlalchemy import select, update

from tests.service.test_schedule import AGING_S, _run, _submit, db_url  # noqa: F401  (db_url: the fixture)
from worker import estimates, jobs, queue_rank, schedule
from worker.db import Job, StageRun, session_scope, utcnow

OWNERS = ("key-a", "key-b", "key-c", "key-d")


def _random_queue(url: str, rng: random.Random, jobs_count: int) -> None:
    for _ in range(jobs_count):
        preset = rng.choice(("draft", "draft", "draft", "standard", "high"))
        drape = rng.random() < 0.15
        job_id = _submit(url, rng.choice(OWNERS), preset=preset, **({"drape": True, "until": None} if drape else {}))
        if rng.random() < 0.35:
            _run(url, job_id, "parse")  # started: its template is queued, and its key was served
    with session_scope(url) as session:  # some heavy stages waited long enough to move up one or two lanes
        for run_id in session.scalars(select(StageRun.id).where(StageRun.state == "queued")).all():
            waited_lanes = rng.choice((0, 0, 1, 2))
            if waited_lanes:
                session.execute(update(StageRun).where(StageRun.id == run_id).values(
                    queued_at=utcnow() - dt.timedelta(seconds=waited_lanes * AGING_S + 5)))


def _expected(order: list[schedule.Queued], job_id: str, stage: str) -> tuple[int, Counter]:
    index = next(i for i, q in enumerate(order) if q.job_id == job_id and q.stage == stage)
    return index, Counter((q.stage, q.preset) for q in order[:index])


@pytest.mark.parametrize("seed", [1, 2])
def test_the_rank_of_every_queued_run_is_its_place_in_the_full_order(db_url, seed):
    rng = random.Random(seed)
    _random_queue(db_url, rng, jobs_count=24)
    with session_scope(db_url) as session:
        now = utcnow()
        order = schedule.queue_order(session, "cpu", lane_aging_s=AGING_S, now=now)
        assert len(order) >= 20
        assert {q.lane for q in order} == {0, 1, 2}, "the queue should hold every lane"
        assert len({q.owner for q in order}) >= 3
        for q in order:
            job = jobs.job_by_id(session, q.job_id)
            run = session.scalars(select(StageRun).where(StageRun.job_id == q.job_id,
                                                         StageRun.stage == q.stage)).one()
            rank = queue_rank.rank_of(session, job, run, lane_aging_s=AGING_S, now=now)
            assert (rank.ahead, rank.stages_ahead) == _expected(order, q.job_id, q.stage), (q.owner, q.stage, q.lane)


def test_a_waiting_job_is_told_its_place_and_the_wait_of_the_stages_ahead(db_url):
    high = _submit(db_url, "key-a", preset="high")
    draft_b = _submit(db_url, "key-b")
    draft_a = _submit(db_url, "key-a")
    with session_scope(db_url) as session:
        waits = {j: queue_rank.waiting_of(session, jobs.job_by_id(session, j), lane_aging_s=AGING_S)
                 for j in (high, draft_b, draft_a)}
        parse_draft_s = estimates.stage_estimate_s(estimates.recorded_stage_s(session), "parse", "draft")
    # the drafts' lane first; in it neither key was served, so key b's (its oldest job is older) goes first
    assert [waits[j].position for j in (draft_b, draft_a, high)] == [1, 2, 3]
    assert [waits[j].eta_s for j in (draft_b, draft_a, high)] == [0.0, round(parse_draft_s, 1),
                                                                  round(2 * parse_draft_s, 1)]
