"""Real jobs through real worker processes: distributed (Redis + PostgreSQL + S3) and embedded (`serve`)."""

from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
import sys
import time

import httpx
import pytest

from garmentdreamer_client import Client
from tests.service.conftest import make_settings
from tests.service.servers import REPO, free_port, wait_for
from worker import jobs
from worker.db import session_scope

PROMPT = "a red t-shirt"
LONG_TEMPLATE_SEEDS = (101, 102)
"""Seeds no other test asks for: these jobs' template stage is a real sew (15-30 s), the window the kill and the
cancel land in; a garment the sewing cache already held would end the stage before they could."""
GLB_MAGIC = b"glTF"


def _stage_attempts(job) -> dict[str, int]:
    return {s.name: s.attempts for s in job.stages}


def _running_stage(settings, job_id: str) -> tuple[str, float] | None:
    with session_scope(settings.resolved_database_url()) as session:
        job = jobs.job_by_id(session, job_id)
        runs = {r.stage: r.state for r in jobs.stage_runs(session, job_id)}
        if job.stage and runs.get(job.stage) == "running":
            return job.stage, job.stage_progress
    return None


def _template_durations_recorded(metrics_text: str) -> float:
    """The count of template durations in /metrics (other tests of the session share the PostgreSQL database)."""
    prefix = 'garmentdreamer_stage_duration_seconds_count{stage="template"} '
    lines = [line for line in metrics_text.splitlines() if line.startswith(prefix)]
    return float(lines[0][len(prefix):]) if lines else 0.0


def test_job_through_redis_postgres_s3_survives_a_sigkilled_worker(distributed_config, start_worker, live_server):
    """One job, distributed mode: the worker is SIGKILLed mid-template, restarted, and only template runs again."""
    settings = make_settings(distributed_config)
    worker = start_worker(distributed_config, name="dist@test")
    with live_server(settings) as server, Client(server.url) as client:
        templates_before = _template_durations_recorded(httpx.get(f"{server.url}/metrics").text)
        job = client.submit(PROMPT, seed=LONG_TEMPLATE_SEEDS[0], until="template")
        wait_for(lambda: (_running_stage(settings, job.id) or ("", 0))[0] == "template", 120, 0.05,
                 "template running")
        worker.kill()  # main process and pool child together, mid-stage
        assert _running_stage(settings, job.id)[0] == "template"  # the record still says running: nobody knows
        start_worker(distributed_config, name="dist@test")  # same name: it resumes its own orphaned stage
        events = []
        final = client.wait(job.id, on_progress=events.append, timeout_s=240)

        assert final.state == "succeeded", final.error
        assert [s.name for s in final.stages] == ["parse", "template", "export"]
        assert all(s.state == "succeeded" for s in final.stages)
        assert _stage_attempts(final) == {"parse": 1, "template": 2, "export": 1}
        started = [(e.data["stage"], e.data["attempt"]) for e in events if e.type == "stage_started"]
        assert started == [("parse", 1), ("template", 1), ("template", 2), ("export", 1)]
        finished = [e.data["stage"] for e in events if e.type == "stage_finished"]
        assert finished == ["parse", "template", "export"]
        assert events[0].data["state"] == "queued" and events[-1].data["state"] == "succeeded"
        assert final.progress == 1.0

        artifacts = {a.name: a for a in client.artifacts(job.id)}
        glb = artifacts["export/garment.glb"]
        raw = httpx.get(f"{server.url}/v1/jobs/{job.id}/artifacts/garment.glb")
        assert raw.status_code == 307 and "X-Amz-Signature" in raw.headers["location"]
        body = httpx.get(raw.headers["location"]).content
        assert body[:4] == GLB_MAGIC and hashlib.sha256(body).hexdigest() == glb.sha256
        assert len(body) == glb.size_bytes
        previews = [e.data["artifact"] for e in events if e.type == "preview"]
        assert previews == ["export/preview-1-preview.png"]  # announced mid-stage, stored at once
        png = client.download(job.id, previews[0], settings.data_dir / "preview.png", artifacts[previews[0]].sha256)
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and artifacts[previews[0]].preview
        paths = client.download_all(job.id, settings.data_dir / "download")  # each checked against its sha256
        assert {p.name for p in paths} >= {"spec.json", "template.ply", "garment.glb", "metrics.json"}
        metrics = json.loads((settings.data_dir / "download" / "metrics.json").read_text())
        assert set(metrics["seconds"]) == {"parse", "template", "export"}  # the newest one holds every stage
        text = httpx.get(f"{server.url}/metrics").text
        assert 'garmentdreamer_jobs{state="succeeded"}' in text
        assert _template_durations_recorded(text) == templates_before + 1  # the killed attempt recorded nothing


def test_cancel_stops_a_running_stage_within_seconds(embedded_config, start_worker, live_server):
    settings = make_settings(embedded_config)
    start_worker(embedded_config, name="embedded@test")
    with live_server(settings) as server, Client(server.url) as client:
        job = client.submit(PROMPT, seed=LONG_TEMPLATE_SEEDS[1], until="template")
        wait_for(lambda: (_running_stage(settings, job.id) or ("", 0))[0] == "template", 120, 0.05,
                 "template running")
        canceled_at = time.monotonic()
        assert client.cancel(job.id).state == "canceled"

        def stage_stopped() -> bool:
            runs = {s.name: s.state for s in client.get(job.id).stages}
            return runs["template"] == "canceled"

        wait_for(stage_stopped, 10, 0.1, "template stopped")
        assert time.monotonic() - canceled_at < 10
        final = client.get(job.id)
        assert final.state == "canceled" and final.error.code == "canceled"
        assert {s.name: (s.state, s.attempts) for s in final.stages}["export"] == ("canceled", 0)
        assert not [a for a in client.artifacts(job.id) if a.stage == "template" and not a.preview]


def test_a_stage_past_its_time_limit_fails_the_job(embedded_config, start_worker, live_server):
    # the splats stage, not the template: a template the sewing cache holds comes back inside 1 s (the old field
    # template did too, in a CI run, and the job rightly succeeded); the Gaussians' optimisation takes many seconds
    config = {**embedded_config, "stage_time_limits_s": {"splats": 1}}
    settings = make_settings(config)
    start_worker(config, name="limits@test")
    with live_server(settings) as server, Client(server.url) as client:
        job = client.submit(PROMPT, seed=0, until="splats")
        final = client.wait(job.id, timeout_s=120)
        assert final.state == "failed" and final.error.code == "time_limit" and final.error.stage == "splats"
        assert "1 s" in final.error.message
        assert {s.name: s.state for s in final.stages}["template"] == "succeeded"


def test_embedded_serve_runs_a_job_for_the_command_line_client(tmp_path):
    port = free_port()
    env = {**os.environ, "GARMENTDREAMER_DATA_DIR": str(tmp_path / "data")}
    log = (tmp_path / "serve.log").open("wb")
    serve = subprocess.Popen([sys.executable, "-m", "pipeline", "serve", "--port", str(port)], cwd=REPO, env=env,
                             stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        url = f"http://127.0.0.1:{port}"
        wait_for(lambda: b"is running at" in (tmp_path / "serve.log").read_bytes(), 60, 0.1, "serve up")
        assert f"{url}/".encode() in (tmp_path / "serve.log").read_bytes()
        done = subprocess.run(
            [sys.executable, "-m", "garmentdreamer_client.cli", "--url", url, "submit", PROMPT, "--until",
             "template", "--wait", "--out", str(tmp_path / "out")],
            cwd=REPO, capture_output=True, text=True, timeout=300,
        )
        assert done.returncode == 0, done.stderr + (tmp_path / "serve.log").read_text()[-3000:]
        assert "100%" in done.stderr  # the progress bar reached the end
        assert (tmp_path / "out" / "garment.glb").read_bytes()[:4] == GLB_MAGIC
        assert (tmp_path / "data" / "jobs.sqlite3").is_file()
        stored = list((tmp_path / "data" / "artifacts" / "jobs").glob("*/export/garment.glb"))
        assert len(stored) == 1 and stored[0].read_bytes() == (tmp_path / "out" / "garment.glb").read_bytes()
    finally:
        serve.send_signal(signal.SIGTERM)  # what a process manager sends; uvicorn re-raises it after shutdown
        serve.wait(40)
    with pytest.raises(ProcessLookupError):  # serve took its worker down with it: the group is empty
        os.killpg(serve.pid, 0)


def test_serve_refuses_a_public_host_without_keys(tmp_path):
    env = {**os.environ, "GARMENTDREAMER_DATA_DIR": str(tmp_path / "data"), "GARMENTDREAMER_API_KEYS": ""}
    done = subprocess.run([sys.executable, "-m", "pipeline", "serve", "--host", "0.0.0.0", "--port", "1"],
                          cwd=REPO, env=env, capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and "--host" in done.stderr and "127.0.0.1" in done.stderr
