"""One stage attempt in-process on the real ``parse`` stage: claim, inputs, upload, record, hand-on, recovery."""

from __future__ import annotations

import datetime as dt
import hashlib
import json

from sqlalchemy import select, update

from pipeline.stage import JobParams
from worker import jobs
from worker.db import StageRun, session_scope, utcnow
from worker.execute import StageExecution, requeue_orphans
from worker.store import make_store


def _new_job(settings, prompt="a red denim mini skirt with pleats") -> str:
    with session_scope(settings.resolved_database_url()) as session:
        job = jobs.create_job(session, owner="anonymous", params=JobParams(prompt=prompt, seed=3),
                              idempotency_key=None)
        jobs.mark_queued(session, job.id, "parse")
        return job.id


def _run(settings, job_id, stage="parse", worker="w@test"):
    return StageExecution(settings, make_store(settings), job_id, stage, worker=worker).run()


def _runs(settings, job_id) -> dict[str, StageRun]:
    with session_scope(settings.resolved_database_url()) as session:
        return {r.stage: r for r in jobs.stage_runs(session, job_id)}


def test_parse_stage_uploads_records_and_queues_the_next(embedded_settings):
    job_id = _new_job(embedded_settings)
    assert _run(embedded_settings, job_id) == "template"
    store = make_store(embedded_settings)
    with session_scope(embedded_settings.resolved_database_url()) as session:
        job = jobs.job_by_id(session, job_id)
        assert job.state == "running" and job.stage == "template"
        assert abs(job.progress - 1 / len(job.plan)) < 1e-9
        artifacts = {a.name: a for a in jobs.artifacts_of(session, job_id)}
        events = [e.type for e in jobs.events_after(session, job_id, 0)]
    assert set(artifacts) == {"parse/spec.json", "parse/metrics.json"}
    spec_bytes = b"".join(store.iter_bytes(artifacts["parse/spec.json"].key))
    assert hashlib.sha256(spec_bytes).hexdigest() == artifacts["parse/spec.json"].sha256
    assert artifacts["parse/spec.json"].key == f"jobs/{job_id}/parse/spec.json"
    spec = json.loads(spec_bytes)
    assert spec["category"] == "skirt" and "pleats" in spec["details"]
    assert events[:3] == ["state", "state", "stage_started"] and events[-1] == "stage_finished"
    runs = _runs(embedded_settings, job_id)
    assert runs["parse"].state == "succeeded" and runs["parse"].attempts == 1
    assert runs["template"].state == "queued"


def test_a_second_delivery_of_a_finished_stage_does_nothing(embedded_settings):
    job_id = _new_job(embedded_settings)
    _run(embedded_settings, job_id)
    assert _run(embedded_settings, job_id) is None
    assert _runs(embedded_settings, job_id)["parse"].attempts == 1


def test_a_stage_whose_worker_died_is_requeued_and_claimed_again(embedded_settings):
    job_id = _new_job(embedded_settings)
    url = embedded_settings.resolved_database_url()
    with session_scope(url) as session:  # a worker claimed parse, then vanished
        claim = jobs.claim_stage(session, job_id, "parse", worker="dead@host", lease_s=60)
    assert claim is not None and claim.attempt == 1
    assert _run(embedded_settings, job_id) is None  # its lease still holds: nobody else may run it
    assert requeue_orphans(embedded_settings) == []
    assert requeue_orphans(embedded_settings, worker="dead@host") == [(job_id, "parse")]
    assert _run(embedded_settings, job_id) == "template"
    assert _runs(embedded_settings, job_id)["parse"].attempts == 2


def test_expired_lease_is_requeued_by_any_sweeper(embedded_settings):
    job_id = _new_job(embedded_settings)
    url = embedded_settings.resolved_database_url()
    with session_scope(url) as session:
        jobs.claim_stage(session, job_id, "parse", worker="dead@host", lease_s=60)
        session.execute(update(StageRun).where(StageRun.job_id == job_id)
                        .values(lease_expires_at=utcnow() - dt.timedelta(seconds=1)))
    assert requeue_orphans(embedded_settings) == [(job_id, "parse")]
    assert requeue_orphans(embedded_settings) == []  # already back in the queue


def test_a_stage_started_too_often_fails_the_job(embedded_config):
    from tests.service.conftest import make_settings

    settings = make_settings({**embedded_config, "max_stage_attempts": 1})
    job_id = _new_job(settings)
    with session_scope(settings.resolved_database_url()) as session:
        jobs.claim_stage(session, job_id, "parse", worker="dead@host", lease_s=60)
    requeue_orphans(settings, worker="dead@host")
    assert _run(settings, job_id) is None
    with session_scope(settings.resolved_database_url()) as session:
        job = jobs.job_by_id(session, job_id)
        assert job.state == "failed" and job.error_code == "attempts_exhausted" and job.error_stage == "parse"


def test_canceled_job_is_not_claimed(embedded_settings):
    job_id = _new_job(embedded_settings)
    with session_scope(embedded_settings.resolved_database_url()) as session:
        jobs.cancel_job(session, jobs.job_by_id(session, job_id))
    assert _run(embedded_settings, job_id) is None
    with session_scope(embedded_settings.resolved_database_url()) as session:
        assert session.scalar(select(StageRun.attempts).where(StageRun.job_id == job_id,
                                                              StageRun.stage == "parse")) == 0


def test_a_stage_error_fails_the_job_naming_code_and_stage(embedded_settings):
    job_id = _new_job(embedded_settings)
    with session_scope(embedded_settings.resolved_database_url()) as session:
        jobs.mark_queued(session, job_id, "template")  # queued without parse having written spec.json
    assert _run(embedded_settings, job_id, stage="template") is None
    with session_scope(embedded_settings.resolved_database_url()) as session:
        job = jobs.job_by_id(session, job_id)
        last = jobs.events_after(session, job_id, 0)[-1]
    assert job.state == "failed" and job.error_code == "missing_artifact" and job.error_stage == "template"
    assert "spec.json" in job.error_message
    assert last.type == "state" and last.data["state"] == "failed" and last.data["error"]["code"] == "missing_artifact"
    assert _runs(embedded_settings, job_id)["template"].state == "failed"


def test_an_orphan_older_than_its_hard_limit_fails_the_job_instead_of_rerunning(embedded_config):
    from tests.service.conftest import make_settings

    settings = make_settings({**embedded_config, "stage_time_limits_s": {"parse": 5}})
    job_id = _new_job(settings)
    with session_scope(settings.resolved_database_url()) as session:
        jobs.claim_stage(session, job_id, "parse", worker="dead@host", lease_s=60)
        session.execute(update(StageRun).where(StageRun.job_id == job_id, StageRun.stage == "parse")
                        .values(started_at=utcnow() - dt.timedelta(seconds=70)))  # hard limit: 5 + 60 s
    assert requeue_orphans(settings, worker="dead@host") == []
    with session_scope(settings.resolved_database_url()) as session:
        job = jobs.job_by_id(session, job_id)
        assert (job.state, job.error_code, job.error_stage) == ("failed", "time_limit", "parse")
        assert "65 s" in job.error_message


def test_concurrent_claims_on_postgres_leave_exactly_one_winner(pg_url, tmp_path):
    from concurrent.futures import ThreadPoolExecutor

    from tests.service.conftest import make_settings

    settings = make_settings({"data_dir": str(tmp_path / "d"), "database_url": pg_url})
    job_id = _new_job(settings)

    def claim(i: int):
        with session_scope(settings.resolved_database_url()) as session:
            return jobs.claim_stage(session, job_id, "parse", worker=f"w{i}@host", lease_s=60)

    with ThreadPoolExecutor(8) as pool:
        claims = [c for c in pool.map(claim, range(16)) if c is not None]
    assert len(claims) == 1 and claims[0].attempt == 1
    with session_scope(settings.resolved_database_url()) as session:
        started = [e for e in jobs.events_after(session, job_id, 0) if e.type == "stage_started"]
    assert len(started) == 1
