"""The status read's cache (api/job_cache.py): a repeated read of an unchanged job runs no ORM query, and every
change a worker, a sweeper or another API process makes shows on the very next read."""

from __future__ import annotations

import contextlib

from fastapi.testclient import TestClient
from sqlalchemy import event

from api.main import create_app
from pipeline.stage import JobParams
from tests.service.conftest import LOCAL_CLIENT, make_settings
from worker import jobs
from worker.db import get_engine, session_scope
from worker.execute import requeue_orphans


def _job(settings, owner: str = "anonymous", seed: int = 0) -> str:
    with session_scope(settings.resolved_database_url()) as session:
        return jobs.create_job(session, owner=owner, idempotency_key=None,
                               params=JobParams(prompt="a red t-shirt", seed=seed, options={"until": "template"})).id


def _claim(settings, job_id: str, stage: str, lease_s: float = 60.0) -> jobs.Claim:
    with session_scope(settings.resolved_database_url()) as session:
        return jobs.claim_stage(session, job_id, stage, worker="w@test", lease_s=lease_s)


@contextlib.contextmanager
def _counted_statements(settings):
    """Statements the ORM engine (every full build of a body) executes meanwhile."""
    statements: list[str] = []
    engine = get_engine(settings.resolved_database_url())

    def count(conn, cursor, statement, *args):
        statements.append(statement)

    event.listen(engine, "before_cursor_execute", count)
    try:
        yield statements
    finally:
        event.remove(engine, "before_cursor_execute", count)


def test_an_unchanged_running_job_is_read_from_the_cache_and_every_write_shows_at_once(embedded_settings):
    job_id = _job(embedded_settings)
    claim = _claim(embedded_settings, job_id, "parse")
    url = embedded_settings.resolved_database_url()
    with TestClient(create_app(embedded_settings), client=LOCAL_CLIENT) as client:
        first = client.get(f"/v1/jobs/{job_id}")
        assert first.status_code == 200 and first.json()["state"] == "running"
        with _counted_statements(embedded_settings) as statements:
            again = client.get(f"/v1/jobs/{job_id}")
        assert again.content == first.content and statements == []  # served whole from the cache

        with session_scope(url) as session:  # a progress write of the worker
            jobs.record_progress(session, claim, 0.5, "halfway", store_event=False)
        assert client.get(f"/v1/jobs/{job_id}").json()["stage_progress"] == 0.5

        with session_scope(url) as session:  # a transient error gives the stage back: only its run changes
            jobs.release_claim(session, claim)
        stages = {s["name"]: s for s in client.get(f"/v1/jobs/{job_id}").json()["stages"]}
        assert (stages["parse"]["state"], stages["parse"]["attempts"]) == ("queued", 0)


def test_a_sweepers_requeue_and_a_canceled_jobs_stopped_stage_show_on_the_next_read(embedded_settings):
    job_id = _job(embedded_settings)
    _claim(embedded_settings, job_id, "parse", lease_s=0.001)  # its worker "died": the lease runs out at once
    with TestClient(create_app(embedded_settings), client=LOCAL_CLIENT) as client:
        assert client.get(f"/v1/jobs/{job_id}").json()["stages"][0]["state"] == "running"
        assert requeue_orphans(embedded_settings) == [(job_id, "parse")]
        assert client.get(f"/v1/jobs/{job_id}").json()["stages"][0]["state"] == "queued"

        claim = _claim(embedded_settings, job_id, "parse")
        assert client.get(f"/v1/jobs/{job_id}").json()["stages"][0]["state"] == "running"
        assert client.post(f"/v1/jobs/{job_id}/cancel").json()["state"] == "canceled"
        with session_scope(embedded_settings.resolved_database_url()) as session:  # the stage notices, stops
            jobs.end_stage(session, claim, state="canceled", code="canceled", message="canceled by the caller")
        body = client.get(f"/v1/jobs/{job_id}").json()
        assert body["state"] == "canceled" and body["stages"][0]["state"] == "canceled"


def test_a_cancel_through_another_api_process_shows_on_this_ones_next_read(embedded_settings):
    job_id = _job(embedded_settings)
    _claim(embedded_settings, job_id, "parse")
    with TestClient(create_app(embedded_settings), client=LOCAL_CLIENT) as one, \
            TestClient(create_app(embedded_settings), client=LOCAL_CLIENT) as other:
        assert one.get(f"/v1/jobs/{job_id}").json()["state"] == "running"
        assert one.get(f"/v1/jobs/{job_id}").json()["state"] == "running"  # cached now
        assert other.post(f"/v1/jobs/{job_id}/cancel").status_code == 200
        assert one.get(f"/v1/jobs/{job_id}").json()["state"] == "canceled"


def test_a_queued_jobs_position_moves_with_the_jobs_ahead_of_it(embedded_settings):
    ahead, behind = _job(embedded_settings, seed=1), _job(embedded_settings, seed=2)
    with TestClient(create_app(embedded_settings), client=LOCAL_CLIENT) as client:
        assert client.get(f"/v1/jobs/{behind}").json()["queue_position"] == 2
        assert client.get(f"/v1/jobs/{behind}").json()["queue_position"] == 2
        client.post(f"/v1/jobs/{ahead}/cancel")  # only the other job's record changes
        assert client.get(f"/v1/jobs/{behind}").json()["queue_position"] == 1


def test_a_cached_body_is_never_served_to_another_key(embedded_config):
    settings = make_settings({**embedded_config, "api_keys": "key-a,key-b"})
    job_id = _job(settings, owner=jobs.owner_of("key-a"))
    _claim(settings, job_id, "parse")
    with TestClient(create_app(settings), client=LOCAL_CLIENT) as client:
        a, b = {"Authorization": "Bearer key-a"}, {"Authorization": "Bearer key-b"}
        assert client.get(f"/v1/jobs/{job_id}", headers=a).status_code == 200
        assert client.get(f"/v1/jobs/{job_id}", headers=a).status_code == 200
        assert client.get(f"/v1/jobs/{job_id}", headers=b).status_code == 404
        assert client.get("/v1/jobs/" + "0" * 32, headers=a).status_code == 404
