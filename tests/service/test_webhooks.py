"""Webhooks on a loopback receiver: a job's end is POSTed to its callback_url, signed (HMAC-SHA256 over
``<t>.<body>`` with the key's secret), retried with a doubling wait until a 2xx, logged on the job; bad or private
URLs are refused at submit with 422 naming callback_url."""

from __future__ import annotations

import hashlib
import hmac
import json
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import pytest
from fastapi.testclient import TestClient

from api.main import create_app
from tests.service.conftest import LOCAL_CLIENT, make_settings
from tests.service.servers import wait_for
from worker import jobs, webhooks
from worker.db import session_scope
from worker.execute import StageExecution
from worker.store import make_store

SECRET = "whsec-test-1"


class Receiver:
    """An HTTP server on loopback that records each POST and answers the next status of ``answers`` (then 200)."""

    def __init__(self, answers: list[int] | None = None) -> None:
        self.answers = list(answers or [])
        self.release = threading.Event()  # the answer waits for it: a POST held in flight
        self.release.set()
        self.received: list[tuple[dict[str, str], bytes]] = []
        receiver = self

        class Handler(BaseHTTPRequestHandler):
            def do_POST(self) -> None:  # noqa: N802 - the http.server name
                body = self.rfile.read(int(self.headers["Content-Length"]))
                receiver.received.append(({k.lower(): v for k, v in self.headers.items()}, body))
                receiver.release.wait(30)
                status = receiver.answers.pop(0) if receiver.answers else 200
                self.send_response(status)
                self.send_header("Content-Length", "0")
                self.end_headers()

            def log_message(self, *args) -> None:
                pass

        self.server = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.url = f"http://127.0.0.1:{self.server.server_address[1]}/hooks/gd"
        threading.Thread(target=self.server.serve_forever, daemon=True).start()

    def close(self) -> None:
        self.server.shutdown()
        self.server.server_close()


@pytest.fixture
def receiver():
    made: list[Receiver] = []

    def make(answers: list[int] | None = None) -> Receiver:
        made.append(Receiver(answers))
        return made[-1]

    yield make
    for r in made:
        r.close()


@pytest.fixture
def hook_settings(embedded_config):
    return make_settings({**embedded_config, "webhook_secrets": {"anonymous": SECRET}, "webhook_allow_private": True,
                          "webhook_retry_s": 0.2, "webhook_max_attempts": 4})


def _verify(headers: dict[str, str], body: bytes, secret: str = SECRET) -> int:
    """What a receiver does: recompute the signature over the raw body; returns the signed timestamp."""
    fields = dict(part.split("=", 1) for part in headers["garmentdreamer-signature"].split(","))
    expected = hmac.new(secret.encode(), f"{fields['t']}.".encode() + body, hashlib.sha256).hexdigest()
    assert hmac.compare_digest(expected, fields["v1"])
    return int(fields["t"])


def _submit(client, url: str, **extra):
    return client.post("/v1/jobs", json={"prompt": "a red t-shirt", "seed": 2, "options": {"until": "template"},
                                         "callback_url": url, **extra})


def test_submit_refuses_callback_urls_that_are_not_public_http(embedded_config):
    strict = make_settings({**embedded_config, "webhook_secrets": {"anonymous": SECRET}})
    keyless = make_settings({**embedded_config, "data_dir": embedded_config["data_dir"] + "-2"})
    cases = {"ftp://example.com/x": "http:// or https://", "hooks.example.com/x": "http:// or https://",
             "http://127.0.0.1:9/x": "loopback, private", "http://localhost:8000/x": "loopback, private",
             "http://10.1.2.3/x": "loopback, private", "http://[::1]/x": "loopback, private",
             "http://169.254.169.254/latest": "loopback, private", "http://u:p@8.8.8.8/": "no user name",
             "http://8.8.8.8:99999/": "http(s) URL"}
    with TestClient(create_app(strict), client=LOCAL_CLIENT) as client:
        for url, reason in cases.items():
            answer = _submit(client, url)
            assert answer.status_code == 422, url
            error = answer.json()["error"]
            assert error["field"] == "callback_url" and reason in error["message"], (url, error)
        too_long = _submit(client, "https://8.8.8.8/" + "a" * 2000)
        assert too_long.status_code == 422 and too_long.json()["error"]["field"] == "callback_url"
        assert client.get("/v1/jobs").json()["items"] == []
    with TestClient(create_app(keyless), client=LOCAL_CLIENT) as client:  # a key without a secret
        answer = _submit(client, "https://8.8.8.8/hook")
        assert answer.status_code == 422 and "no webhook secret" in answer.json()["error"]["message"]


def test_a_canceled_job_posts_a_signed_job_canceled_retried_until_delivered(hook_settings, receiver):
    hook = receiver([500, 503])
    with TestClient(create_app(hook_settings), client=LOCAL_CLIENT) as client:
        job = _submit(client, hook.url).json()
        assert job["callback_url"] == hook.url and job["webhook_deliveries"] == []
        assert client.post(f"/v1/jobs/{job['id']}/cancel").status_code == 200  # first POST after the answer
        assert len(hook.received) == 1
        wait_for(lambda: webhooks.deliver_due(hook_settings) or len(hook.received) >= 3, 10, 0.05, "retries")
        assert webhooks.deliver_due(hook_settings) == []  # delivered: nothing more to send
        log = client.get(f"/v1/jobs/{job['id']}").json()["webhook_deliveries"]
    assert [(d["attempt"], d["status_code"], d["delivered"]) for d in log] == [
        (1, 500, False), (2, 503, False), (3, 200, True)]
    assert [d["event"] for d in log] == ["job.canceled"] * 3
    times = [_verify(headers, body) for headers, body in hook.received]
    assert all(abs(t - time.time()) < 60 for t in times)
    headers, body = hook.received[-1]
    assert headers["garmentdreamer-event"] == "job.canceled" and headers["content-type"] == "application/json"
    assert {h["garmentdreamer-delivery"] for h, _ in hook.received} == {f"{job['id']}.job.canceled"}
    sent = json.loads(body)
    assert sent["type"] == "job.canceled" and sent["job"]["id"] == job["id"]
    assert sent["job"]["state"] == "canceled" and sent["job"]["error"]["code"] == "canceled"
    tampered = body.replace(b"canceled", b"succeeded", 1)
    with pytest.raises(AssertionError):
        _verify(headers, tampered)
    with pytest.raises(AssertionError):
        _verify(headers, body, secret="another key's secret")


def test_a_succeeded_job_posts_job_succeeded_with_its_outputs(hook_settings, receiver):
    hook = receiver()
    with TestClient(create_app(hook_settings), client=LOCAL_CLIENT) as client:
        job_id = _submit(client, hook.url).json()["id"]
        stage = "parse"
        while stage is not None:
            stage = StageExecution(hook_settings, make_store(hook_settings), job_id, stage, worker="hook@test").run()
        assert hook.received == []  # the worker sends it after the stage that ended the job; here the sweeper does
        assert webhooks.deliver_due(hook_settings) == [job_id]
        body = client.get(f"/v1/jobs/{job_id}").json()
    headers, raw = hook.received[0]
    _verify(headers, raw)
    sent = json.loads(raw)
    assert sent["type"] == "job.succeeded" and sent["job"]["state"] == "succeeded"
    assert [(o["name"], o["sha256"]) for o in sent["job"]["outputs"]] == [
        (o["name"], o["sha256"]) for o in body["outputs"]]
    assert body["webhook_deliveries"][0]["delivered"] is True


def test_a_failed_job_posts_job_failed_and_a_dead_receiver_is_given_up(hook_settings, receiver):
    hook = receiver([500] * 10)
    with TestClient(create_app(hook_settings), client=LOCAL_CLIENT) as client:
        job_id = _submit(client, hook.url).json()["id"]
        with session_scope(hook_settings.resolved_database_url()) as session:
            jobs.fail_queued_stage(session, job_id, "parse", code="no_worker", message="no worker serves 'cpu'")
        deadline = time.monotonic() + 15
        while len(hook.received) < 4 and time.monotonic() < deadline:
            webhooks.deliver_due(hook_settings)
            time.sleep(0.05)
        time.sleep(0.5)
        assert webhooks.deliver_due(hook_settings) == [] and len(hook.received) == 4  # webhook_max_attempts
        log = client.get(f"/v1/jobs/{job_id}").json()["webhook_deliveries"]
    assert [(d["event"], d["status_code"]) for d in log] == [("job.failed", 500)] * 4
    assert [json.loads(b)["job"]["error"]["code"] for _, b in hook.received] == ["no_worker"] * 4


def test_a_post_in_flight_is_shown_unsent_until_its_answer_is_recorded(hook_settings, receiver):
    hook = receiver()
    hook.release.clear()
    with TestClient(create_app(hook_settings), client=LOCAL_CLIENT) as client:
        job_id = _submit(client, hook.url).json()["id"]
        with session_scope(hook_settings.resolved_database_url()) as session:
            jobs.cancel_job(session, jobs.job_by_id(session, job_id))
        sender = threading.Thread(target=webhooks.deliver, args=(hook_settings, job_id))
        sender.start()
        try:
            wait_for(lambda: hook.received, 10, 0.02, "POST received")
            (held,) = client.get(f"/v1/jobs/{job_id}").json()["webhook_deliveries"]
            assert (held["sent"], held["status_code"], held["delivered"], held["error"]) == (False, None, False, None)
        finally:
            hook.release.set()
            sender.join(30)
        (done,) = client.get(f"/v1/jobs/{job_id}").json()["webhook_deliveries"]
        assert (done["sent"], done["status_code"], done["delivered"]) == (True, 200, True)


def test_an_idempotent_replay_must_name_the_same_callback(hook_settings, receiver):
    hook = receiver()
    with TestClient(create_app(hook_settings), client=LOCAL_CLIENT) as client:
        first = _submit(client, hook.url, seed=0)
        key = {"Idempotency-Key": "hook-replay-1"}
        created = client.post("/v1/jobs", headers=key, json={"prompt": "a red t-shirt", "callback_url": hook.url})
        again = client.post("/v1/jobs", headers=key, json={"prompt": "a red t-shirt", "callback_url": hook.url})
        other = client.post("/v1/jobs", headers=key, json={"prompt": "a red t-shirt",
                                                           "callback_url": hook.url + "/other"})
    assert first.status_code == created.status_code == again.status_code == 202
    assert again.json()["id"] == created.json()["id"]
    assert other.status_code == 409


def test_the_worker_posts_the_webhook_as_soon_as_the_job_ends(embedded_config, start_worker, live_server, receiver):
    from garmentdreamer_client import Client

    hook = receiver()
    config = {**embedded_config, "webhook_secrets": {"anonymous": SECRET}, "webhook_allow_private": True}
    settings = make_settings(config)  # the sweeper runs every 30 s here: a POST within seconds is the worker's own
    start_worker(config, name="hooks@test")
    with live_server(settings) as server, Client(server.url) as client:
        submitted = client.submit("a red t-shirt", seed=0, until="template", callback_url=hook.url)
        assert submitted.callback_url == hook.url
        job = client.wait(submitted.id, timeout_s=240)
        assert job.state == "succeeded"
        wait_for(lambda: hook.received, 5, 0.05, "webhook received")
        # the row is written before the POST: the receiver can have the body before the answer is recorded
        delivered = wait_for(lambda: [d for d in client.get(job.id).webhook_deliveries if d.sent], 5, 0.05,
                             "delivery logged")
        assert delivered[0].event == "job.succeeded" and delivered[0].status_code == 200
    headers, body = hook.received[0]
    _verify(headers, body)
    assert json.loads(body)["type"] == "job.succeeded" and json.loads(body)["job"]["outputs"][0]["kind"] == "glb"


def test_concurrent_sweepers_on_postgres_send_each_attempt_once(distributed_config, receiver):
    hook = receiver()
    settings = make_settings({**distributed_config, "webhook_secrets": {"anonymous": SECRET},
                              "webhook_allow_private": True})
    with TestClient(create_app(settings), client=LOCAL_CLIENT) as client:
        job_id = _submit(client, hook.url).json()["id"]
    with session_scope(settings.resolved_database_url()) as session:  # canceled without the API's own first POST
        jobs.cancel_job(session, jobs.job_by_id(session, job_id))
    results: list[object] = []
    start = threading.Barrier(6)

    def sweeper() -> None:
        start.wait()
        try:
            results.append(webhooks.deliver(settings, job_id))
        except Exception as exc:  # noqa: BLE001 - the test reports any failure below
            results.append(exc)

    threads = [threading.Thread(target=sweeper) for _ in range(6)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(30)
    assert len(hook.received) == 1 and results.count(True) == 1
    assert all(r is None for r in results if r is not True), results
