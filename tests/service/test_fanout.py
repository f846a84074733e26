"""Progress fan-out through Redis pub/sub: a committed event wakes every follower of the job at once."""

from __future__ import annotations

import time

import redis
from fastapi.testclient import TestClient

from api.main import create_app
from tests.service.conftest import LOCAL_CLIENT, make_settings
from worker.notify import job_channel


def test_cancel_publishes_on_the_jobs_channel_and_sse_ends(embedded_config, redis_url):
    url, prefix = redis_url
    settings = make_settings({**embedded_config, "redis_url": url, "redis_key_prefix": f"{prefix}fanout:"})
    listener = redis.Redis.from_url(url).pubsub()
    with TestClient(create_app(settings), client=LOCAL_CLIENT) as client:
        job_id = client.post("/v1/jobs", json={"prompt": "a red t-shirt"}).json()["id"]
        listener.subscribe(job_channel(settings, job_id))
        assert listener.get_message(timeout=2)["type"] == "subscribe"
        client.post(f"/v1/jobs/{job_id}/cancel")
        deadline, message = time.monotonic() + 5, None
        while message is None and time.monotonic() < deadline:
            message = listener.get_message(ignore_subscribe_messages=True, timeout=1)
        assert message is not None and message["channel"].decode() == f"{prefix}fanout:job:{job_id}"
        stream = client.get(f"/v1/jobs/{job_id}/events")
        assert stream.status_code == 200 and stream.text.count("event: state") == 2
    listener.close()


def test_rate_limit_is_shared_by_api_processes_through_redis(embedded_config, redis_url):
    url, prefix = redis_url
    config = {**embedded_config, "redis_url": url, "redis_key_prefix": f"{prefix}rate-{time.time_ns()}:",
              "rate_limit_per_minute": 4, "api_keys": "key-a"}
    settings = make_settings(config)
    headers = {"Authorization": "Bearer key-a"}
    with (TestClient(create_app(settings), client=LOCAL_CLIENT) as first,
          TestClient(create_app(settings), client=LOCAL_CLIENT) as second):
        if time.time() % 60 > 50:  # keep the requests inside one clock-minute window
            time.sleep(61 - time.time() % 60)
        codes = [client.get("/v1/jobs", headers=headers).status_code for client in (first, second) * 3]
        assert codes == [200] * 4 + [429, 429]
        limited = second.get("/v1/jobs", headers=headers)
        assert limited.status_code == 429 and 1 <= int(limited.headers["retry-after"]) <= 60
