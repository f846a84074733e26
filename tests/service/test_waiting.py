"""Honest waiting: a job whose next stage is queued says so (before its first stage and between two), on
``GET /v1/jobs/{id}``, as a ``waiting`` SSE event, in the SDK and in the command line's progress bar.

No worker runs here: stages are claimed and finished on the records by hand (what a worker does around a stage),
with chosen durations, so the positions and the estimates are known exactly.
"""

from __future__ import annotations

import io

from fastapi.testclient import TestClient

from api.main import create_app
from tests.service.conftest import LOCAL_CLIENT
from garmentdreamer_client import Client
from garmentdreamer_client.cli import ProgressBar
from worker import estimates, jobs
from worker.db import session_scope


def _step(settings, job_id: str, stage: str, seconds: float = 1.0, finish: bool = True):
    url = settings.resolved_database_url()
    with session_scope(url) as session:
        claim = jobs.claim_stage(session, job_id, stage, worker="w@test", lease_s=60)
        assert claim is not None
    if finish:
        with session_scope(url) as session:
            jobs.finish_stage(session, claim, seconds=seconds, files=[])


def _submit(client: TestClient, prompt: str = "a red t-shirt") -> str:
    response = client.post("/v1/jobs", json={"prompt": prompt, "options": {"until": "template"}})
    assert response.status_code == 202, response.text
    return response.json()["id"]


def test_a_running_job_whose_next_stage_is_queued_reports_its_place_and_wait(embedded_settings):
    estimates.forget_recorded()  # recorded times are cached for a few seconds per process
    with TestClient(create_app(embedded_settings), client=LOCAL_CLIENT) as client:
        first, second = _submit(client), _submit(client)
        body = client.get(f"/v1/jobs/{second}").json()
        assert body["state"] == "queued" and body["queue_position"] == 2
        assert body["waiting"] == {"stage": "parse", "queue": "cpu", "position": 2, "ahead": 1,
                                   "eta_s": estimates.default_stage_s("parse", "draft")}

        _step(embedded_settings, first, "parse")
        body = client.get(f"/v1/jobs/{first}").json()
        # between two stages: running, and its queued template goes first (a started job before later ones)
        assert body["state"] == "running" and body["queue_position"] == 1
        assert body["waiting"] == {"stage": "template", "queue": "cpu", "position": 1, "ahead": 0, "eta_s": 0.0}
        assert [s["state"] for s in body["stages"]] == ["succeeded", "queued", "pending"]
        assert client.get(f"/v1/jobs/{second}").json()["waiting"]["eta_s"] == \
            estimates.default_stage_s("template", "draft")

        _step(embedded_settings, first, "template", finish=False)  # now running: the slot is busy
        body = client.get(f"/v1/jobs/{first}").json()
        assert body["waiting"] is None and body["queue_position"] is None
        waiting = client.get(f"/v1/jobs/{second}").json()["waiting"]
        assert waiting["position"] == 1 and waiting["ahead"] == 1  # the running template is ahead of it
        assert 0 <= waiting["eta_s"] <= estimates.default_stage_s("template", "draft")


def test_the_estimate_comes_from_recorded_stage_times_and_reaches_sse_sdk_and_cli(embedded_settings, live_server):
    estimates.forget_recorded()
    with TestClient(create_app(embedded_settings), client=LOCAL_CLIENT) as client:
        done = _submit(client)
        for stage, seconds in (("parse", 0.5), ("template", 42.0), ("export", 3.0)):
            _step(embedded_settings, done, stage, seconds)
        ahead, behind = _submit(client), _submit(client)
        _step(embedded_settings, ahead, "parse")  # its template (42 s recorded for draft) goes before behind's parse
    estimates.forget_recorded()

    with live_server(embedded_settings) as server, Client(server.url) as sdk:
        job = sdk.get(behind)
        assert job.waiting is not None and job.waiting.describe() == "parse: waiting (1 ahead, ~42 s)"
        assert job.queue_position == 2
        bar_out = io.StringIO()
        bar = ProgressBar(bar_out)
        seen = []
        for event in sdk.events(behind):
            seen.append(event)
            bar(event)
            if event.type == "waiting":
                break
    waiting = seen[-1]
    assert [e.type for e in seen] == ["state", "waiting"]  # the stored history, then the live position
    assert seen[0].id > 0 and waiting.id == 0  # not stored, no id of its own: a reconnect resumes after seen[0]
    assert waiting.data["ahead"] == 1 and waiting.data["eta_s"] == 42.0 and waiting.data["position"] == 2
    assert waiting.describe() == "parse: waiting (1 ahead, ~42 s)"
    assert bar_out.getvalue().splitlines()[-1].endswith("  0% parse: waiting (1 ahead, ~42 s)")
