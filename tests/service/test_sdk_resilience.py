"""The SDK against a live server: wait's timeout holds while a stage is silent, 429/503 are retried after the
server's Retry-After, submit always sends an Idempotency-Key, a corrupt download never replaces the file."""

from __future__ import annotations

import ast
import threading
import time

import httpx
import pytest

from garmentdreamer_client import ApiError, Client
from garmentdreamer_client.models import Event
from tests.service.conftest import make_settings
from tests.service.servers import REPO
from worker import jobs
from worker.db import Job, session_scope
from worker.execute import StageExecution
from worker.store import make_store


def test_wait_times_out_while_the_job_sends_nothing(embedded_settings, live_server):
    with live_server(embedded_settings) as server, Client(server.url) as client:
        job = client.submit("a red t-shirt")  # no worker: after its first event the stream only pings
        outcome: list[object] = []

        def follow() -> None:
            started = time.monotonic()
            try:
                client.wait(job.id, timeout_s=1.5)
                outcome.append("returned")
            except TimeoutError as exc:
                outcome.append((exc, time.monotonic() - started))

        follower = threading.Thread(target=follow, daemon=True)
        follower.start()
        follower.join(12)
        with Client(server.url) as other:
            other.cancel(job.id)  # ends the stream, should the follower still be reading it
        follower.join(10)
    assert outcome and isinstance(outcome[0], tuple), outcome
    error, seconds = outcome[0]
    assert job.id in str(error) and 1.4 <= seconds < 5.0


def test_429_is_retried_after_the_servers_retry_after(embedded_config, live_server):
    settings = make_settings({**embedded_config, "rate_limit_per_minute": 60})  # one request back per second
    with live_server(settings) as server:
        with httpx.Client(base_url=server.url) as raw:
            while raw.get("/v1/jobs").status_code != 429:  # spend the key's whole budget
                pass
        with Client(server.url, retries=0) as impatient, pytest.raises(ApiError) as refused:
            impatient.list()
        assert refused.value.status == 429 and refused.value.retry_after_s >= 1
        started = time.monotonic()
        with Client(server.url) as client:
            page = client.list()
        assert page.items == [] and time.monotonic() - started >= 0.5  # it waited for a token, then succeeded


def test_submit_sends_an_idempotency_key_of_its_own(embedded_settings, live_server):
    with live_server(embedded_settings) as server, Client(server.url) as client:
        first = client.submit("a red t-shirt")
        second = client.submit("a red t-shirt")  # a new call is a new request: a new job
        given = client.submit("a blue skirt", idempotency_key="mine-1")
    assert first.id != second.id
    with session_scope(embedded_settings.resolved_database_url()) as session:
        keys = {job.id: job.idempotency_key for job in session.query(Job)}
    assert keys[first.id] and keys[second.id] and keys[first.id] != keys[second.id]
    assert keys[given.id] == "mine-1"


def test_a_download_that_does_not_match_its_checksum_leaves_the_old_file(embedded_settings, live_server, tmp_path):
    with session_scope(embedded_settings.resolved_database_url()) as session:
        from pipeline.stage import JobParams

        job_id = jobs.create_job(session, owner="anonymous", params=JobParams(prompt="a navy skirt"),
                                 idempotency_key=None).id
    StageExecution(embedded_settings, make_store(embedded_settings), job_id, "parse", worker="t@test").run()
    with session_scope(embedded_settings.resolved_database_url()) as session:
        spec = jobs.find_artifact(session, job_id, "parse/spec.json")
    stored = embedded_settings.resolved_store_dir() / spec.key
    stored.write_bytes(stored.read_bytes().replace(b"skirt", b"shirt"))  # same length, other bytes
    dest = tmp_path / "out" / "spec.json"
    dest.parent.mkdir()
    dest.write_text("the copy from yesterday")
    with live_server(embedded_settings) as server, Client(server.url) as client:
        with pytest.raises(ApiError) as mismatch:
            client.download(job_id, "parse/spec.json", dest, sha256=spec.sha256)
        assert mismatch.value.code == "checksum_mismatch"
        assert dest.read_text() == "the copy from yesterday"
        assert sorted(p.name for p in dest.parent.iterdir()) == ["spec.json"]  # no partial file left behind
        metrics = client.download(job_id, "parse/metrics.json", dest.parent, sha256=None)
        assert metrics == dest.parent / "metrics.json" and metrics.read_bytes().startswith(b"{")


def test_the_readme_examples_callback_takes_what_wait_passes():
    readme = (REPO / "sdk" / "README.md").read_text()
    code = "\n".join(block.split("\n", 1)[1] for block in readme.split("```python")[1:]
                     for block in [block.split("```")[0]])
    calls = [node for node in ast.walk(ast.parse(code)) if isinstance(node, ast.keyword)
             and node.arg == "on_progress"]
    assert calls, "the README shows wait(on_progress=...)"
    for keyword in calls:
        callback = eval(compile(ast.Expression(keyword.value), "README", "eval"))  # noqa: S307 (our own README)
        callback(Event(id=3, type="progress", data={"stage": "splats", "progress": 0.25}))
        callback(Event(id=4, type="state", data={"state": "queued"}))


def test_503_is_retried_after_its_retry_after_with_the_same_idempotency_key(embedded_config, live_server):
    from tests.service.servers import free_port

    down = make_settings({**embedded_config, "broker_url": f"redis://127.0.0.1:{free_port()}/0"})
    with live_server(down) as server, Client(server.url, retries=1) as client:
        started = time.monotonic()
        with pytest.raises(ApiError) as refused:
            client.submit("a red t-shirt")
        waited = time.monotonic() - started
    assert refused.value.status == 503 and refused.value.code == "broker_unavailable"
    assert waited >= 5.0  # the server's Retry-After: 5, between the two attempts
    with session_scope(down.resolved_database_url()) as session:
        attempts = list(session.query(Job))
    # two attempts, both refused; neither keeps the key, so a later retry with it queues a fresh job
    assert len(attempts) == 2 and {j.state for j in attempts} == {"failed"}
    assert {j.idempotency_key for j in attempts} == {None}


def test_retry_wait_reads_seconds_or_an_http_date_and_backs_off_without_one():
    import email.utils

    from garmentdreamer_client.client import MAX_RETRY_WAIT_S, retry_wait_s

    def answer(**headers) -> httpx.Response:
        return httpx.Response(429, headers=headers)

    assert retry_wait_s(answer(**{"Retry-After": "3"}), 0) == 3.0
    soon = email.utils.formatdate(time.time() + 8, usegmt=True)
    assert 6.0 <= retry_wait_s(answer(**{"Retry-After": soon}), 0) <= 8.5
    assert retry_wait_s(answer(**{"Retry-After": "86400"}), 0) == MAX_RETRY_WAIT_S
    waits = [retry_wait_s(answer(), attempt) for attempt in range(4)]
    assert all(0.25 * 2**i <= w <= 0.5 * 2**i for i, w in enumerate(waits))  # doubling, with jitter
