"""What a submit and a cached status read cost in statements and thread hops (BENCHMARKS.md, Service): counted, not
timed, so a change that brings a removed round trip back fails here whatever the machine's load."""

from __future__ import annotations

from fastapi.testclient import TestClient

import api.routes.jobs as job_routes
from api.main import create_app
from tests.service.conftest import LOCAL_CLIENT
from tests.service.test_status_cache import _claim, _counted_statements, _job


def test_a_submit_inserts_its_stage_runs_at_once_and_reads_no_worker_beats_for_embedded_plugins(embedded_settings):
    with TestClient(create_app(embedded_settings), client=LOCAL_CLIENT) as client:
        client.post("/v1/jobs", json={"prompt": "a red t-shirt"})  # a queue to stand in
        with _counted_statements(embedded_settings) as statements:
            response = client.post("/v1/jobs", json={"prompt": "a green hoodie", "seed": 3})
        assert response.status_code == 202
        body = response.json()
        assert response.headers["location"] == f"/v1/jobs/{body['id']}"
        assert body["queue_position"] == 2 and len(body["stages"]) > 1
        inserts = [s for s in statements if s.startswith("INSERT INTO stage_runs")]
        assert len(inserts) == 1  # one statement for all the runs
        assert not any("FROM worker_beats" in s for s in statements)  # every worker runs the embedded plug-ins
        assert not any("WHERE jobs.seq = " in s for s in statements)  # no expired column of the new job re-read
        # the body the route sends itself is the one a read of the same job gives
        assert client.get(f"/v1/jobs/{body['id']}").json()["stages"] == body["stages"]


def test_a_cached_status_read_on_sqlite_takes_no_thread_pool_hop(embedded_settings, monkeypatch):
    job_id = _job(embedded_settings)
    _claim(embedded_settings, job_id, "parse")
    hops: list[str] = []
    real = job_routes.run_in_threadpool

    async def counted(function, *args, **kwargs):
        hops.append(function.__name__)
        return await real(function, *args, **kwargs)

    monkeypatch.setattr(job_routes, "run_in_threadpool", counted)
    with TestClient(create_app(embedded_settings), client=LOCAL_CLIENT) as client:
        first = client.get(f"/v1/jobs/{job_id}")
        assert hops == ["_built_job_body"]  # the full build runs in the thread pool
        again = client.get(f"/v1/jobs/{job_id}")
        assert again.content == first.content and hops == ["_built_job_body"]  # served on the event loop
