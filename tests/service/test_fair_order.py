"""Real jobs through one real worker slot, on Redis (+ PostgreSQL + S3) and on the embedded filesystem broker:
a started job finishes before a later job of its key starts, and another key's job is not held behind them.

Everything is submitted before the worker starts, so the broker holds every first-stage message at once: in the
broker's FIFO order (the behaviour before the fair scheduler) the second job of key a starts before the first one
finishes, and key b's job waits behind both.
"""

from __future__ import annotations

import datetime as dt

import pytest

from garmentdreamer_client import Client
from tests.service.conftest import make_settings

KEYS = "key-a,key-b"


def _at(stamp: str) -> dt.datetime:
    return dt.datetime.fromisoformat(stamp.replace("Z", "+00:00"))


@pytest.mark.parametrize("mode", ["redis", "filesystem"])
def test_one_slot_runs_started_jobs_first_and_keys_in_turn(mode, request, start_worker, live_server):
    base = request.getfixturevalue("distributed_config" if mode == "redis" else "embedded_config")
    config = {**base, "api_keys": KEYS}
    settings = make_settings(config)
    with live_server(settings) as server, Client(server.url, api_key="key-a") as a, \
            Client(server.url, api_key="key-b") as b:
        # one garment for all three: the sewing cache sews it once a test run (the order is the worker's, not the
        # stage's length: one slot runs one stage at a time)
        a1, a2 = a.submit("a red t-shirt", seed=0, until="template"), a.submit("a red t-shirt", seed=0, until="template")
        b1 = b.submit("a red t-shirt", seed=0, until="template")
        assert [a.get(a2.id).queue_position, b.get(b1.id).queue_position] == [3, 2]  # b's turn comes before a2's
        start_worker(config, name=f"fair-{mode}@test")
        done = {job.id: client.wait(job.id, timeout_s=300) for client, job in ((a, a1), (a, a2), (b, b1))}

    assert all(job.state == "succeeded" for job in done.values()), [j.error for j in done.values()]
    first, second, other = done[a1.id], done[a2.id], done[b1.id]
    assert _at(first.finished_at) <= _at(second.started_at)  # key a's jobs one after the other, in submit order
    assert _at(other.finished_at) <= _at(second.started_at)  # key b's job was not held behind key a's second
    assert _at(other.started_at) <= _at(first.finished_at)  # ...and took turns with key a's first
