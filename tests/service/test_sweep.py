"""Issue 17.4 with real worker processes: a queued stage whose message was lost is sent again and the job
finishes; a job whose next stage's queue no live worker serves fails with a reason instead of staying queued.

The lost message is made the way it happens: the job is committed and its first message never sent (the API died
between its commit and its send).
"""

from __future__ import annotations

import datetime as dt

import pytest
from sqlalchemy import update

from pipeline.stage import JobParams
from tests.service.conftest import make_settings
from tests.service.servers import wait_for
from worker import jobs, sweep
from worker.db import StageRun, session_scope, utcnow

FAST_SWEEP = {"stage_lease_s": 2.0, "stage_resend_after_s": 1.0, "unserved_fail_after_s": 1.0}


def _committed_never_sent(settings, queued_s_ago: float = 5.0) -> str:
    with session_scope(settings.resolved_database_url()) as session:
        job = jobs.create_job(session, owner="anonymous", idempotency_key=None,
                              params=JobParams(prompt="a red t-shirt", seed=0, options={"until": "template"}))
        session.flush()
        session.execute(update(StageRun).where(StageRun.job_id == job.id, StageRun.state == "queued")
                        .values(queued_at=utcnow() - dt.timedelta(seconds=queued_s_ago)))
        return job.id


def _job(settings, job_id):
    with session_scope(settings.resolved_database_url()) as session:
        job = jobs.job_by_id(session, job_id)
        return job.state, job.error_code, job.error_message


def test_a_stage_sent_again_is_not_sent_again_at_every_sweep(embedded_config):
    """A re-sent message a worker has taken but not started is off the broker's queue too (found by the fault
    campaign: a re-send every sweep while the worker's new pool child started)."""
    settings = make_settings({**embedded_config, "stage_resend_after_s": 30.0})
    job_id = _committed_never_sent(settings, queued_s_ago=60.0)
    now = utcnow()
    nothing_on_the_broker = lambda queue: 0  # noqa: E731
    assert sweep.lost_messages(settings, nothing_on_the_broker, now) == [(job_id, "parse")]
    for later_s in (2.0, 29.0):  # the next sweeps within the resend interval
        assert sweep.lost_messages(settings, nothing_on_the_broker, now + dt.timedelta(seconds=later_s)) == []
    assert sweep.lost_messages(settings, nothing_on_the_broker, now + dt.timedelta(seconds=31)) == \
        [(job_id, "parse")]


@pytest.mark.parametrize("mode", ["redis", "filesystem"])
def test_a_stage_whose_message_was_lost_is_sent_again(mode, request, start_worker):
    base = request.getfixturevalue("distributed_config" if mode == "redis" else "embedded_config")
    config = {**base, **FAST_SWEEP}
    settings = make_settings(config)
    job_id = _committed_never_sent(settings)
    start_worker(config, name=f"resend-{mode}@test")
    wait_for(lambda: _job(settings, job_id)[0] in ("succeeded", "failed"), 180, 0.2, "job ended")
    assert _job(settings, job_id) == ("succeeded", None, None)
    with session_scope(settings.resolved_database_url()) as session:
        assert {r.stage: r.attempts for r in jobs.stage_runs(session, job_id)} == \
            {"parse": 1, "template": 1, "export": 1}  # sent again once, run once


def test_a_job_whose_queue_no_worker_serves_fails_with_a_reason(embedded_config, start_worker):
    config = {**embedded_config, **FAST_SWEEP}
    settings = make_settings(config)
    job_id = _committed_never_sent(settings)
    with session_scope(settings.resolved_database_url()) as session:  # its first stage needs the gpu queue
        session.execute(update(StageRun).where(StageRun.job_id == job_id, StageRun.stage == "parse")
                        .values(queue="gpu"))
    start_worker(config, name="cpu-only@test", queues="cpu")
    wait_for(lambda: _job(settings, job_id)[0] == "failed", 60, 0.2, "job failed")
    state, code, message = _job(settings, job_id)
    assert code == "no_worker" and "'gpu' queue" in message and "'parse'" in message
    with session_scope(settings.resolved_database_url()) as session:
        runs = {r.stage: r.state for r in jobs.stage_runs(session, job_id)}
    assert runs == {"parse": "failed", "template": "canceled", "export": "canceled"}
