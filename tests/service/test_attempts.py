"""Issue 17.1 / 17.2 / 17.6 on the real stages and the real local store: a retried stage that makes previews
succeeds, a stale attempt cannot replace the winner's objects, a stored object is never written twice, and a
failed progress or preview write does not stop (and so re-run) a stage."""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import pytest
from fastapi.testclient import TestClient
from sqlalchemy import update

from api.main import create_app
from tests.service.conftest import LOCAL_CLIENT
from pipeline.stage import JobParams
from worker import jobs
from worker.db import StageRun, session_scope, utcnow
from worker.execute import StageExecution, TransientError
from worker.store import LocalStore, StoreUnavailable, artifact_key, make_store

DEAD_DB = "postgresql+psycopg2://nobody@127.0.0.1:1/none"


class FailsOnce:
    """The real local store, except that storing ``file`` fails once, as an unreachable store would."""

    def __init__(self, store: LocalStore, file: str) -> None:
        self.store, self.file, self.failed = store, file, False

    def put_file(self, key, path, *, overwrite=False):
        if key.endswith("/" + self.file) and not self.failed:
            self.failed = True
            raise StoreUnavailable(f"injected: {key}")
        return self.store.put_file(key, path, overwrite=overwrite)

    def __getattr__(self, name):
        return getattr(self.store, name)


def _job(settings, until="template") -> str:
    with session_scope(settings.resolved_database_url()) as session:
        return jobs.create_job(session, owner="anonymous", idempotency_key=None,
                               params=JobParams(prompt="a red t-shirt", seed=0, options={"until": until})).id


def _run(settings, job_id, stage, store=None, worker="w@test"):
    return StageExecution(settings, store or make_store(settings), job_id, stage, worker=worker).run()


def _stored_matches_records(settings, job_id) -> dict[str, bool]:
    store = make_store(settings)
    with session_scope(settings.resolved_database_url()) as session:
        rows = jobs.artifacts_of(session, job_id)
    return {row.name: hashlib.sha256(b"".join(store.iter_bytes(row.key))).hexdigest() == row.sha256
            and os.path.getsize(store._path(row.key)) == row.size_bytes for row in rows}


def test_a_retried_stage_that_makes_previews_succeeds_and_keeps_both_attempts_previews(embedded_settings):
    job_id = _job(embedded_settings)
    assert _run(embedded_settings, job_id, "parse") == "template"
    assert _run(embedded_settings, job_id, "template") == "export"
    flaky = FailsOnce(make_store(embedded_settings), "garment.glb")
    with pytest.raises(TransientError):  # attempt 1 stored its preview, then the store failed on an output
        _run(embedded_settings, job_id, "export", store=flaky)
    first_preview = make_store(embedded_settings)._path(artifact_key(job_id, "export", "preview-1-preview.png"))
    first_inode = first_preview.stat().st_ino
    assert _run(embedded_settings, job_id, "export") is None  # attempt 2, as the task's retry runs it

    with session_scope(embedded_settings.resolved_database_url()) as session:
        job = jobs.job_by_id(session, job_id)
        previews = sorted(a.name for a in jobs.artifacts_of(session, job_id) if a.preview)
    assert job.state == "succeeded", (job.error_code, job.error_message)
    assert previews == ["export/preview-1-preview.png", "export/preview-2-preview.png"]
    assert first_preview.stat().st_ino == first_inode  # attempt 1's object was not written again
    assert all(_stored_matches_records(embedded_settings, job_id).values())


def test_a_stale_attempt_cannot_replace_the_winners_outputs(embedded_settings, tmp_path):
    job_id = _job(embedded_settings)
    url = embedded_settings.resolved_database_url()
    stale = StageExecution(embedded_settings, make_store(embedded_settings), job_id, "parse", worker="slow@test")
    with session_scope(url) as session:
        stale.claim = jobs.claim_stage(session, job_id, "parse", worker="slow@test", lease_s=60)
        session.execute(update(StageRun).where(StageRun.job_id == job_id)  # its lease ran out: it looked dead
                        .values(lease_expires_at=utcnow()))
    assert _run(embedded_settings, job_id, "parse", worker="winner@test") == "template"  # re-claimed and done

    out = tmp_path / "stale-out"
    out.mkdir()
    (out / "spec.json").write_text(json.dumps({"category": "not what the winner stored"}))
    try:
        stale._upload(out, ("spec.json",))
        refused = None
    except Exception as exc:  # noqa: BLE001 - which one is asserted below
        refused = type(exc).__name__
    assert all(_stored_matches_records(embedded_settings, job_id).values())  # the winner's bytes, as recorded
    assert refused == "StaleAttempt"
    with TestClient(create_app(embedded_settings), client=LOCAL_CLIENT) as client:
        served = client.get(f"/v1/jobs/{job_id}/artifacts/parse/spec.json")
    assert served.status_code == 200 and json.loads(served.content)["category"] == "t-shirt"
    assert int(served.headers["content-length"]) == len(served.content)


def test_an_object_left_by_a_dead_attempt_is_kept_and_the_new_one_stored_beside_it(embedded_settings):
    job_id = _job(embedded_settings)
    store = make_store(embedded_settings)
    leftover = store._path(artifact_key(job_id, "parse", "spec.json"))
    leftover.parent.mkdir(parents=True, exist_ok=True)
    leftover.write_bytes(b"half of a dead attempt's upload")  # stored, never recorded
    assert _run(embedded_settings, job_id, "parse") == "template"
    assert leftover.read_bytes() == b"half of a dead attempt's upload"  # never written twice
    with session_scope(embedded_settings.resolved_database_url()) as session:
        spec = jobs.find_artifact(session, job_id, "parse/spec.json")
    assert spec.key != artifact_key(job_id, "parse", "spec.json") and spec.key.endswith("-spec.json")
    assert all(_stored_matches_records(embedded_settings, job_id).values())
    with TestClient(create_app(embedded_settings), client=LOCAL_CLIENT) as client:
        served = client.get(f"/v1/jobs/{job_id}/artifacts/spec.json")
    assert json.loads(served.content)["category"] == "t-shirt"


def test_a_download_whose_object_no_longer_matches_its_record_is_refused(embedded_settings):
    job_id = _job(embedded_settings)
    _run(embedded_settings, job_id, "parse")
    with session_scope(embedded_settings.resolved_database_url()) as session:
        key = jobs.find_artifact(session, job_id, "parse/spec.json").key
    Path(make_store(embedded_settings)._path(key)).write_bytes(b"{}")  # replaced behind the service's back
    with TestClient(create_app(embedded_settings), client=LOCAL_CLIENT) as client:
        served = client.get(f"/v1/jobs/{job_id}/artifacts/parse/spec.json")
    assert served.status_code == 500 and served.json()["error"]["code"] == "artifact_mismatch"


def test_failed_progress_preview_and_cancel_reads_do_not_stop_the_stage(embedded_settings, tmp_path):
    job_id = _job(embedded_settings)
    execution = StageExecution(embedded_settings, make_store(embedded_settings), job_id, "parse", worker="w@test")
    with session_scope(embedded_settings.resolved_database_url()) as session:
        execution.claim = jobs.claim_stage(session, job_id, "parse", worker="w@test", lease_s=60)
    execution._workdir = tmp_path
    (tmp_path / "preview.png").write_bytes(b"\x89PNG not really")
    execution.db_url = DEAD_DB  # the database goes away mid-stage
    execution._on_progress(0.5, "halfway")  # would raise OperationalError and re-run the stage
    execution._on_preview("preview.png")
    assert execution._is_canceled() is False
