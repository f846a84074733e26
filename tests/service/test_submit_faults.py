"""A submit that fails (the broker is down) leaves nothing that a retry with the same Idempotency-Key replays."""

from __future__ import annotations

from fastapi.testclient import TestClient

from api.main import create_app
from tests.service.conftest import LOCAL_CLIENT, make_settings
from tests.service.servers import free_port
from worker import jobs
from worker.db import session_scope


def test_retry_after_503_with_the_same_idempotency_key_queues_a_new_job(embedded_config):
    down = make_settings({**embedded_config, "broker_url": f"redis://127.0.0.1:{free_port()}/0"})
    headers = {"Idempotency-Key": "order-7"}
    body = {"prompt": "a red t-shirt", "seed": 3}
    with TestClient(create_app(down), client=LOCAL_CLIENT) as client:
        refused = client.post("/v1/jobs", json=body, headers=headers)
    assert refused.status_code == 503 and refused.json()["error"]["code"] == "broker_unavailable"
    assert refused.headers["retry-after"] == "5"

    up = make_settings(embedded_config)  # same data folder, the filesystem broker answers
    with TestClient(create_app(up), client=LOCAL_CLIENT) as client:
        retried = client.post("/v1/jobs", json=body, headers=headers)
        assert retried.status_code == 202, retried.text
        job = retried.json()
        assert job["state"] == "queued" and job["error"] is None
        assert client.post("/v1/jobs", json=body, headers=headers).json()["id"] == job["id"]  # replays the live one
        listed = client.get("/v1/jobs").json()["items"]
    # the refused attempt stays on record as failed (it never ran), but no longer holds the key
    assert [j["state"] for j in listed] == ["queued", "failed"]
    with session_scope(up.resolved_database_url()) as session:
        assert jobs.find_idempotent(session, "anonymous", "order-7").id == job["id"]
