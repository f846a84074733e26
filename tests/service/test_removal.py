"""Deleting and expiring jobs (``worker.retention``): the record is kept as ``deleted`` / ``expired``, every stored
object under the job's prefix goes (local folder and S3), downloads answer 410 naming the job, a running job is
canceled first, a stage that outlives its job's deletion keeps nothing, and a removal the store's absence
interrupted is finished by the sweeper."""

from __future__ import annotations

import datetime as dt
from pathlib import Path

import boto3
import pytest
from fastapi.testclient import TestClient
from sqlalchemy import update

from api.main import create_app
from pipeline.stage import JobParams
from tests.service.conftest import LOCAL_CLIENT, make_settings
from tests.service.servers import wait_for
from worker import jobs, retention
from worker.db import Job, session_scope, utcnow
from worker.execute import StageExecution
from worker.settings import Settings
from worker.store import make_store

DEAD_S3 = "http://127.0.0.1:1"


def _job(settings, until: str = "template", owner: str = "anonymous") -> str:
    with session_scope(settings.resolved_database_url()) as session:
        return jobs.create_job(session, owner=owner, idempotency_key=None,
                               params=JobParams(prompt="a red t-shirt", seed=0, options={"until": until})).id


def _run(settings, job_id: str, stage: str, execution=StageExecution) -> str | None:
    return execution(settings, make_store(settings), job_id, stage, worker="removal@test").run()


def _record(settings, job_id: str) -> Job:
    with session_scope(settings.resolved_database_url()) as session:
        return jobs.job_by_id(session, job_id)


def _artifact_count(settings, job_id: str) -> int:
    with session_scope(settings.resolved_database_url()) as session:
        return len(jobs.artifacts_of(session, job_id))


def _local_files(settings, job_id: str) -> list[Path]:
    folder = settings.resolved_store_dir() / "jobs" / job_id
    return [p for p in folder.rglob("*") if p.is_file()] if folder.exists() else []


def _s3_keys(settings, job_id: str) -> list[str]:
    client = boto3.client("s3", endpoint_url=settings.s3_endpoint_url, region_name="us-east-1",
                          aws_access_key_id="test", aws_secret_access_key="test")
    listing = client.list_objects_v2(Bucket=settings.s3_bucket, Prefix=f"jobs/{job_id}/")
    return [item["Key"] for item in listing.get("Contents", [])]


def _cancel(settings, job_id: str) -> None:
    with session_scope(settings.resolved_database_url()) as session:
        jobs.cancel_job(session, jobs.job_by_id(session, job_id))


def _ended_ago(settings, job_id: str, seconds: float) -> None:
    with session_scope(settings.resolved_database_url()) as session:
        session.execute(update(Job).where(Job.id == job_id)
                        .values(finished_at=utcnow() - dt.timedelta(seconds=seconds)))


def test_deleting_a_running_job_cancels_it_removes_its_artifacts_and_keeps_the_record(embedded_settings):
    job_id = _job(embedded_settings)
    assert _run(embedded_settings, job_id, "parse") == "template"  # running: parse stored, template queued
    assert _local_files(embedded_settings, job_id)
    with TestClient(create_app(embedded_settings), client=LOCAL_CLIENT) as client:
        assert client.get(f"/v1/jobs/{job_id}/artifacts/parse/spec.json").status_code == 200
        answer = client.delete(f"/v1/jobs/{job_id}")
        assert answer.status_code == 204 and answer.content == b""

        body = client.get(f"/v1/jobs/{job_id}").json()
        assert body["state"] == "deleted" and body["outputs"] == []
        assert body["error"]["code"] == "canceled"  # it was canceled first
        assert [s["state"] for s in body["stages"]] == ["succeeded", "canceled", "canceled"]
        for path in (f"/v1/jobs/{job_id}/artifacts/parse/spec.json", f"/v1/jobs/{job_id}/artifacts/spec.json",
                     f"/v1/jobs/{job_id}/artifacts"):
            gone = client.get(path)
            assert gone.status_code == 410, path
            assert gone.json()["error"]["code"] == "job_deleted" and job_id in gone.json()["error"]["message"]
        assert client.delete(f"/v1/jobs/{job_id}").status_code == 204  # deleting again is harmless
        assert client.get("/v1/jobs", params={"state": "deleted"}).json()["items"][0]["id"] == job_id
        states = [e.data["state"] for e in _events(embedded_settings, job_id) if e.type == "state"]
        assert states[-2:] == ["canceled", "deleted"]
        assert client.get(f"/v1/jobs/{job_id}/events").status_code == 200  # replays, then ends with the job
    assert _local_files(embedded_settings, job_id) == [] and _artifact_count(embedded_settings, job_id) == 0
    assert _record(embedded_settings, job_id).removed_at is not None
    assert _run(embedded_settings, job_id, "template") is None  # a late message finds nothing to run


def _events(settings, job_id):
    with session_scope(settings.resolved_database_url()) as session:
        return jobs.events_after(session, job_id, 0)


def test_another_keys_job_cannot_be_deleted(embedded_config):
    settings = make_settings({**embedded_config, "api_keys": "key-a,key-b"})
    job_id = _job(settings, owner=jobs.owner_of("key-a"))
    with TestClient(create_app(settings), client=LOCAL_CLIENT) as client:
        other = client.delete(f"/v1/jobs/{job_id}", headers={"Authorization": "Bearer key-b"})
        assert other.status_code == 404 and other.json()["error"]["code"] == "not_found"
        assert client.delete(f"/v1/jobs/{job_id}").status_code == 401
    assert _record(settings, job_id).state == "queued"


class DeletedBeforeItsFinish(StageExecution):
    """The real stage attempt; its job is deleted after it uploaded its outputs and before it records them."""

    def _finish(self, recorded):
        retention.delete_job(self.settings, self.store, self.job_id)
        return super()._finish(recorded)


def test_a_stage_that_finishes_after_its_job_was_deleted_keeps_nothing(embedded_settings):
    job_id = _job(embedded_settings)
    assert _run(embedded_settings, job_id, "parse") == "template"
    assert _run(embedded_settings, job_id, "template", DeletedBeforeItsFinish) is None
    record = _record(embedded_settings, job_id)
    assert record.state == "deleted" and record.removed_at is not None
    assert _local_files(embedded_settings, job_id) == []  # template.ply was uploaded, then removed again
    assert _artifact_count(embedded_settings, job_id) == 0


def test_delete_on_s3_removes_every_object_under_the_jobs_prefix(distributed_config, tmp_path):
    settings = make_settings(distributed_config)
    job_id = _job(settings)
    assert _run(settings, job_id, "parse") == "template"
    stray = tmp_path / "stray.bin"
    stray.write_bytes(b"left by an attempt that died before recording it")
    make_store(settings).put_file(f"jobs/{job_id}/template/0123456789ab-template.ply", stray)
    assert len(_s3_keys(settings, job_id)) == 3  # spec.json, metrics.json, the unrecorded one
    with TestClient(create_app(settings), client=LOCAL_CLIENT) as client:
        assert client.delete(f"/v1/jobs/{job_id}").status_code == 204
        assert client.get(f"/v1/jobs/{job_id}/artifacts/spec.json").status_code == 410
    assert _s3_keys(settings, job_id) == []
    assert _record(settings, job_id).state == "deleted"


def test_a_delete_while_the_store_is_down_is_finished_by_the_sweeper(distributed_config):
    settings = make_settings(distributed_config)
    job_id = _job(settings)
    assert _run(settings, job_id, "parse") == "template"
    down = Settings(**{**distributed_config, "s3_endpoint_url": DEAD_S3})
    with TestClient(create_app(down), client=LOCAL_CLIENT) as client:
        assert client.delete(f"/v1/jobs/{job_id}").status_code == 204  # the state changed; removal waits
        assert client.get(f"/v1/jobs/{job_id}/artifacts/spec.json").status_code == 410
    record = _record(settings, job_id)
    assert record.state == "deleted" and record.removed_at is None
    assert len(_s3_keys(settings, job_id)) == 2
    assert retention.remove_pending(settings, make_store(settings)) == [job_id]
    assert _s3_keys(settings, job_id) == [] and _record(settings, job_id).removed_at is not None
    assert retention.remove_pending(settings, make_store(settings)) == []


def test_ended_jobs_expire_after_the_retention_and_active_or_recent_ones_stay(embedded_config):
    settings = make_settings({**embedded_config, "job_retention_s": 3600})
    old, recent, active = _job(settings), _job(settings), _job(settings)
    for job_id in (old, recent):
        assert _run(settings, job_id, "parse") == "template"
        _cancel(settings, job_id)
    _ended_ago(settings, old, 7200)
    with session_scope(settings.resolved_database_url()) as session:  # queued for two hours: not an ended job
        session.execute(update(Job).where(Job.id == active).values(created_at=utcnow() - dt.timedelta(hours=2)))
    off = make_settings({**embedded_config, "job_retention_s": 0})
    assert retention.expire_due(off, make_store(off)) == []  # 0: nothing ever expires

    assert retention.expire_due(settings, make_store(settings)) == [old]
    assert retention.expire_due(settings, make_store(settings)) == []  # each job expires once
    assert {job_id: _record(settings, job_id).state for job_id in (old, recent, active)} == {
        old: "expired", recent: "canceled", active: "queued"}
    assert _local_files(settings, old) == [] and _artifact_count(settings, old) == 0
    assert _local_files(settings, recent) and _artifact_count(settings, recent) == 2
    with TestClient(create_app(settings), client=LOCAL_CLIENT) as client:
        gone = client.get(f"/v1/jobs/{old}/artifacts/parse/spec.json")
        assert gone.status_code == 410 and gone.json()["error"]["code"] == "job_expired"
        assert old in gone.json()["error"]["message"]
        kept = client.get(f"/v1/jobs/{recent}").json()
        finished = dt.datetime.fromisoformat(kept["finished_at"])
        assert dt.datetime.fromisoformat(kept["retained_until"]) == finished + dt.timedelta(seconds=3600)
        assert client.get(f"/v1/jobs/{old}").json()["retained_until"] is None
        assert client.get(f"/v1/jobs/{active}").json()["retained_until"] is None


def test_a_workers_sweeper_expires_a_finished_job_and_the_sdk_sees_it(embedded_config, start_worker, live_server):
    from garmentdreamer_client import ApiError, Client

    config = {**embedded_config, "job_retention_s": 4, "stage_lease_s": 2}  # the sweeper runs every second
    settings = make_settings(config)
    start_worker(config, name="retention@test")
    with live_server(settings) as server, Client(server.url) as client:
        job = client.wait(client.submit("a red t-shirt", seed=0, until="template").id, timeout_s=240)
        assert job.state == "succeeded" and job.output("glb") is not None
        glb = job.output("glb")
        path = client.download(job.id, glb.name, Path(settings.data_dir) / "garment.glb", glb.sha256)
        assert path.read_bytes()[:4] == b"glTF" and job.retained_until is not None

        expired = wait_for(lambda: (j := client.get(job.id)).state == "expired" and j, 60, 0.5, "job expired")
        assert expired.outputs == [] and expired.done
        with pytest.raises(ApiError) as raised:
            client.download(job.id, glb.name, Path(settings.data_dir) / "again.glb")
        assert raised.value.status == 410 and raised.value.code == "job_expired" and job.id in raised.value.message
        assert _local_files(settings, job.id) == []

        second = client.submit("a red t-shirt", seed=0, until="template")
        client.delete(second.id)
        assert client.get(second.id).state == "deleted"


def test_the_openapi_document_has_delete_and_the_410s(client):
    paths = client.get("/openapi.json").json()["paths"]
    delete = paths["/v1/jobs/{job_id}"]["delete"]["responses"]
    assert "204" in delete and "404" in delete
    for path in ("/v1/jobs/{job_id}/artifacts", "/v1/jobs/{job_id}/artifacts/{name}"):
        gone = paths[path]["get"]["responses"]["410"]
        assert gone["content"]["application/json"]["schema"] == {"$ref": "#/components/schemas/ErrorBody"}


def test_the_command_line_client_deletes_a_job(embedded_settings, live_server, capsys):
    from garmentdreamer_client.cli import main

    job_id = _job(embedded_settings)
    with live_server(embedded_settings) as server:
        assert main(["--url", server.url, "delete", job_id]) == 0
        assert main(["--url", server.url, "get", job_id]) == 0
        assert '"state": "deleted"' in capsys.readouterr().out
        assert main(["--url", server.url, "delete", "0" * 32]) == 2  # no such job: an error, said so
        assert "404 not_found" in capsys.readouterr().err
