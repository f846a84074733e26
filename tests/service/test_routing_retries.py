"""One routing table (by each stage's queue) and transient store errors handed back for a retry."""

from __future__ import annotations

import pytest
from sqlalchemy import select

from pipeline.registry import STAGES, plan
from pipeline.stage import JobParams
from worker import jobs
from worker.celery_config import make_celery, routing_table, stage_task_name
from worker.db import StageRun, session_scope
from worker.execute import StageExecution, TransientError, give_up_stage
from worker.settings import Settings
from worker.store import S3Store
from tests.service.servers import free_port


def test_every_stage_routes_to_its_own_queue(embedded_settings):
    app = make_celery(embedded_settings)
    table = routing_table()
    assert set(table) == {stage_task_name(s.name) for s in STAGES}
    for stage in STAGES:
        route = app.amqp.router.route({}, stage_task_name(stage.name), args=["x"])
        assert route["queue"].name == stage.queue
    assert app.conf.task_acks_late and app.conf.task_reject_on_worker_lost
    assert app.conf.worker_prefetch_multiplier == 1


def test_an_unreachable_store_releases_the_stage_for_a_retry(embedded_settings):
    with session_scope(embedded_settings.resolved_database_url()) as session:
        job_id = jobs.create_job(session, owner="anonymous", params=JobParams(prompt="a red t-shirt"),
                                 idempotency_key=None).id
    down = S3Store(Settings(store="s3", s3_bucket="garmentdreamer-test",
                            s3_endpoint_url=f"http://127.0.0.1:{free_port()}", s3_access_key_id="x",
                            s3_secret_access_key="y"))
    with pytest.raises(TransientError):
        StageExecution(embedded_settings, down, job_id, "parse", worker="w@test").run()
    with session_scope(embedded_settings.resolved_database_url()) as session:
        run = session.scalar(select(StageRun).where(StageRun.job_id == job_id, StageRun.stage == "parse"))
        job = jobs.job_by_id(session, job_id)
    assert run.state == "queued" and run.attempts == 0 and run.claim_token is None  # the retry may claim it
    assert job.state == "running" and job.error_code is None


def test_a_task_that_exhausts_its_retries_fails_the_job(embedded_settings):
    with session_scope(embedded_settings.resolved_database_url()) as session:
        job_id = jobs.create_job(session, owner="anonymous", params=JobParams(prompt="a red t-shirt"),
                                 idempotency_key=None).id
    give_up_stage(embedded_settings, job_id, "parse", TransientError("connection refused"))
    with session_scope(embedded_settings.resolved_database_url()) as session:
        job = jobs.job_by_id(session, job_id)
        runs = {r.stage: r.state for r in jobs.stage_runs(session, job_id)}
    assert job.state == "failed" and job.error_code == "service_unavailable" and job.error_stage == "parse"
    later = [s.name for s in plan(None)][1:]
    assert runs == {"parse": "failed", **{name: "canceled" for name in later}}
