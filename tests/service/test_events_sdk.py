"""SSE over a live server read by the SDK: order, ids, Last-Event-ID replay, the end of the stream, 204 after."""

from __future__ import annotations

import asyncio
import json
import threading

import httpx
import pytest

from garmentdreamer_client import ApiError, AsyncClient, Client
from garmentdreamer_client.sse import SseParser
from worker.execute import StageExecution
from worker.store import make_store


def test_sse_parser_handles_multiline_data_comments_and_ids():
    parser = SseParser()
    lines = [": ping", "id: 7", "event: progress", "data: {\"a\":", "data: 1}", "", "data: x", ""]
    messages = [m for m in (parser.feed(line) for line in lines) if m is not None]
    # the second message has no id of its own (a waiting event): the stream's last id carries over, its own stays None
    assert [(m.id, m.last_event_id, m.event, m.data) for m in messages] == [
        ("7", "7", "progress", '{"a":\n1}'), (None, "7", None, "x")]


def test_sdk_follows_a_job_to_its_end_and_replays_after_last_event_id(embedded_settings, live_server):
    with live_server(embedded_settings) as server, Client(server.url) as client:
        job = client.submit("a red denim mini skirt with pleats", seed=2, idempotency_key="k1")
        assert client.submit("a red denim mini skirt with pleats", seed=2, idempotency_key="k1").id == job.id
        seen = []

        def follow() -> None:
            seen.extend(client.events(job.id))

        follower = threading.Thread(target=follow)
        follower.start()
        # the real parse stage runs here (the test stands in for the worker), then the caller cancels
        StageExecution(embedded_settings, make_store(embedded_settings), job.id, "parse", worker="t@test").run()
        assert client.cancel(job.id).state == "canceled"
        follower.join(20)
        assert not follower.is_alive()

        types = [e.type for e in seen]
        assert types[0] == "state" and seen[0].data["state"] == "queued"
        assert "stage_started" in types and "stage_finished" in types
        finished = next(e for e in seen if e.type == "stage_finished")
        assert finished.data["stage"] == "parse" and "spec.json" in finished.data["files"]
        assert seen[-1].ends_job and seen[-1].data["state"] == "canceled"
        # a waiting event is not stored (id 0) and comes whenever the queue is asked between stored ones
        assert all(e.id == 0 for e in seen if e.type == "waiting")
        stored = [e for e in seen if e.type != "waiting"]
        assert [e.id for e in stored] == sorted({e.id for e in stored})  # increasing, no repeats

        replay = [e for e in client.events(job.id, last_event_id=stored[2].id) if e.type != "waiting"]
        assert [e.id for e in replay] == [e.id for e in stored[3:]]
        assert list(client.events(job.id, last_event_id=seen[-1].id)) == []
        raw = httpx.get(f"{server.url}/v1/jobs/{job.id}/events", headers={"Last-Event-ID": str(seen[-1].id)})
        assert raw.status_code == 204

        final = client.wait(job.id)
        assert final.state == "canceled" and final.error.code == "canceled"
        names = {a.name for a in client.artifacts(job.id)}
        assert names == {"parse/spec.json", "parse/metrics.json"}
        paths = client.download_all(job.id, embedded_settings.data_dir / "dl")
        assert sorted(p.name for p in paths) == ["metrics.json", "spec.json"]
        assert b'"category": "skirt"' in (embedded_settings.data_dir / "dl" / "spec.json").read_bytes()


def test_async_client_and_error_mapping(embedded_settings, live_server):
    async def scenario(url: str) -> None:
        async with AsyncClient(url) as client:
            job = await client.submit("a blue t-shirt", until="template")
            assert job.options == {"until": "template"}
            page = await client.list(limit=5)
            assert page.items[0].id == job.id
            await client.cancel(job.id)
            events = [e async for e in client.events(job.id)]
            assert events[-1].data["state"] == "canceled"
            assert (await client.wait(job.id, timeout_s=10)).state == "canceled"
            with pytest.raises(ApiError) as caught:
                await client.submit("")
            assert caught.value.status == 422 and caught.value.field == "prompt"
            with pytest.raises(ApiError) as missing:
                await client.get("0" * 32)
            assert missing.value.status == 404

    with live_server(embedded_settings) as server:
        _run_in_own_loop(scenario(server.url))


def _run_in_own_loop(coro) -> None:
    """asyncio.run on a thread of its own: the browser tests' Playwright keeps a loop running on the main thread."""
    errors: list[BaseException] = []

    def target() -> None:
        try:
            asyncio.run(coro)
        except BaseException as exc:  # re-raised on the test's thread so pytest reports it
            errors.append(exc)

    thread = threading.Thread(target=target)
    thread.start()
    thread.join(timeout=120)
    assert not thread.is_alive(), "the async scenario did not finish in 120 s"
    if errors:
        raise errors[0]


def test_command_line_get_list_cancel_download(embedded_settings, live_server, capsys, tmp_path):
    from garmentdreamer_client.cli import main

    with live_server(embedded_settings) as server:
        url = ["--url", server.url]
        assert main([*url, "submit", "a navy blue knee-length skirt", "--seed", "4"]) == 0
        job_id = capsys.readouterr().out.strip()
        assert main([*url, "list"]) == 0 and job_id in capsys.readouterr().out
        StageExecution(embedded_settings, make_store(embedded_settings), job_id, "parse", worker="t@test").run()
        assert main([*url, "cancel", job_id]) == 0
        assert json.loads(capsys.readouterr().out)["state"] == "canceled"
        assert main([*url, "get", job_id]) == 0
        shown = json.loads(capsys.readouterr().out)
        assert shown["id"] == job_id and shown["seed"] == 4
        assert main([*url, "download", job_id, "--out", str(tmp_path / "one"), "--name", "spec.json"]) == 0
        assert json.loads((tmp_path / "one").read_text())["category"] == "skirt"
        assert main([*url, "get", "f" * 32]) == 2 and "404" in capsys.readouterr().err
        assert main(["--url", "http://127.0.0.1:9", "list"]) == 2
        assert "cannot reach" in capsys.readouterr().err
