"""Issue 17's fault campaign, against real worker processes, PostgreSQL, Redis and seaweedfs.

- SIGKILL of the worker's pool child in the middle of every stage that makes previews (splats, deform, texture,
  drape, export), and of the whole worker (main process and child) mid-export: the job succeeds, every stored
  object's sha256 matches its record, and no stage that had finished runs again.
- Redis (broker and fan-out) restarted during a job; PostgreSQL restarted during a job; seaweedfs restarted
  while a stage uploads: the job completes or fails naming why, a resubmitted job succeeds, nothing stored is lost.

The restart tests use servers of their own (``tests/service/faults.py``): the machine's Redis and PostgreSQL are
shared. Kills land mid-stage deterministically: a gate (a row lock) holds the stage short of its uploads until the
kill (see ``faults.py``). Cost: one draft job with a cheap real drape (three frames at 4 fps)
and six re-run stage attempts (splats and texture die early; deform halfway), then three template jobs and their
resubmissions. Measured at a load average of 5-6 on 2 cores: 443 s for the kill test, 19-46 s for each restart test,
9.5 min for the file (over the 4 min it was meant to take; a quiet machine has not been seen this session).
"""

from __future__ import annotations

import contextlib
import hashlib
import time
import uuid

import httpx
import pytest

from garmentdreamer_client import Client
from tests.service import faults
from tests.service.conftest import make_settings
from tests.service.servers import SeaweedS3, wait_for
from pipeline.stage import JobParams
from worker import jobs
from worker.db import session_scope
from worker.execute import requeue_orphans

PROMPT = "a red t-shirt"
CHEAP_DRAPE = {"drape": True, "motion": "rest", "seconds": 0.25, "fps": 4.0}
"""A cheap real drape: at 4 fps, two settle frames (the drape settles 0.5 s) and one frame of motion."""
LEASE_S = 10.0
"""A killed child's stage is taken back after its lease runs out: short, so the campaign does not wait long, but
not so short that a live stage loses it (3 s did, at a load average of 9 on 2 cores: its renewals came late)."""


def _attempts(settings, job_id) -> dict[str, int]:
    with session_scope(settings.resolved_database_url()) as session:
        return {run.stage: run.attempts for run in jobs.stage_runs(session, job_id)}


def _job_row(settings, job_id):
    with session_scope(settings.resolved_database_url()) as session:
        job = jobs.job_by_id(session, job_id)
        session.expunge(job)
        return job


@pytest.mark.slow
@pytest.mark.campaign
def test_sigkill_mid_every_preview_stage_loses_nothing_and_reruns_only_the_killed_stage(
        distributed_config, start_worker, live_server):
    config = {**distributed_config, "stage_lease_s": LEASE_S}
    settings = make_settings(config)
    url = settings.resolved_database_url()
    worker = start_worker(config, name="faults@test")
    # (stage, attempt to kill, when, what dies): the child in each preview stage; export's second attempt loses the
    # whole worker (no main process left to redeliver: the restarted one resumes its own orphaned stage). Splats
    # and texture make their previews last, so they die early (at their first progress), which keeps the campaign
    # short; deform (a preview halfway), drape and export die after a preview that their next attempt must not
    # write over.
    kills = [("splats", 1, "progress", "child"), ("deform", 1, "preview", "child"),
             ("texture", 1, "progress", "child"), ("drape", 1, "preview", "child"),
             ("export", 1, "preview", "child"), ("export", 2, "preview", "worker")]
    with live_server(settings) as server, Client(server.url) as client:
        job = client.submit(PROMPT, seed=11, options=CHEAP_DRAPE)
        assert job.stages and [s.name for s in job.stages][-2:] == ["drape", "export"]
        previews_seen: dict[str, int] = {}
        for stage, attempt, when, what in kills:
            faults.wait_event(settings, job.id, "stage_started", 600, stage=stage, attempt=attempt)
            with faults.gated(url, job.id, stage) as gate:
                assert (gate.state, gate.attempts) == ("running", attempt), f"{stage}: the gate came too late"
                if when == "progress":
                    wait_for(lambda: _job_row(settings, job.id).stage_progress > 0.05, 600, 0.05,
                             f"{stage} attempt {attempt} under way")
                else:
                    seen = previews_seen.get(stage, 0)
                    wait_for(lambda: sum(1 for e in faults.events(settings, job.id)
                                         if e["type"] == "preview" and e["stage"] == stage) > seen,
                             600, 0.05, f"a preview of {stage} attempt {attempt}")
                    previews_seen[stage] = seen + 1
                if what == "child":
                    faults.kill_pool_child(worker.process.pid)
                else:
                    worker.kill()
            if what == "worker":
                worker = start_worker(config, name="faults@test")  # same name: it takes back its own stage

        final = client.wait(job.id, timeout_s=900)
        assert final.state == "succeeded", (final.error, worker.log_tail())
        assert _attempts(settings, job.id) == {"parse": 1, "template": 1, "splats": 2, "deform": 2, "texture": 2,
                                               "drape": 2, "export": 3}
        stored_events = faults.events(settings, job.id)
        started = [(e["stage"], e["attempt"]) for e in stored_events if e["type"] == "stage_started"]
        assert started == [("parse", 1), ("template", 1), ("splats", 1), ("splats", 2), ("deform", 1),
                           ("deform", 2), ("texture", 1), ("texture", 2), ("drape", 1), ("drape", 2),
                           ("export", 1), ("export", 2), ("export", 3)]
        finished = [e["stage"] for e in stored_events if e["type"] == "stage_finished"]
        assert finished == ["parse", "template", "splats", "deform", "texture", "drape", "export"]  # each once

        assert faults.stored_mismatches(settings, job.id) == {}
        recorded = faults.recorded_artifacts(settings, job.id)
        keys = [key for _, key in recorded]
        assert len(keys) == len(set(keys))  # no object recorded twice
        export_previews = sorted(name for name, _ in recorded if name.startswith("export/preview-"))
        # one per attempt: the two killed attempts' previews are kept beside the winner's, none written over
        assert export_previews == [f"export/preview-{n}-preview.png" for n in (1, 2, 3)]
        glb = next(o for o in final.outputs if o.name == "export/garment.glb")
        body = httpx.get(glb.url).content
        assert body[:4] == b"glTF" and hashlib.sha256(body).hexdigest() == glb.sha256


def test_the_sweeper_skips_a_run_row_held_locked_and_never_stalls_the_jobs_writes(distributed_config):
    """PostgreSQL: a sweeper that met a locked run row while holding its job row stalled that job's progress writes
    (found by this campaign's gate). It skips such a row until its next sweep."""
    settings = make_settings(distributed_config)
    url = settings.resolved_database_url()
    with session_scope(url) as session:
        job_id = jobs.create_job(session, owner="anonymous", idempotency_key=None,
                                 params=JobParams(prompt=PROMPT, options={"until": "template"})).id
    with session_scope(url) as session:  # a lease that has already run out: an orphan for the sweeper
        claim = jobs.claim_stage(session, job_id, "parse", worker="gone@test", lease_s=0.001)
    with faults.gated(url, job_id, "parse"):
        started = time.monotonic()
        assert requeue_orphans(settings) == []  # skipped, not waited for
        with session_scope(url) as session:  # the stage's own progress write goes through meanwhile
            jobs.record_progress(session, claim, 0.5, "halfway", store_event=False)
        assert time.monotonic() - started < 5
    assert requeue_orphans(settings) == [(job_id, "parse")]  # the next sweep takes it
    assert {r.stage: r.state for r in jobs_runs(settings, job_id)}["parse"] == "queued"


def jobs_runs(settings, job_id):
    with session_scope(settings.resolved_database_url()) as session:
        return jobs.stage_runs(session, job_id)


def _distributed_private(tmp_path, distributed_config, **overrides):
    """The session's distributed settings with a fresh key prefix (a job of its own), changed by ``overrides``."""
    prefix = f"gdfault-{uuid.uuid4().hex[:8]}:"
    return {**distributed_config, "redis_key_prefix": prefix, "broker_key_prefix": prefix, **overrides}


@contextlib.contextmanager
def _template_held_at_its_uploads(settings, job_id):
    """The job's template stage computed and held short of its uploads (the gate) while the body runs.

    The fault must land while the stage is running, however fast it is: CI's machine ran the field template
    between two of the throttled progress writes, so a wait for its progress never saw it running (300 s lost)."""
    faults.wait_event(settings, job_id, "stage_started", 300, stage="template", attempt=1)
    with faults.gated(settings.resolved_database_url(), job_id, "template") as gate:
        assert (gate.state, gate.attempts) == ("running", 1), "the gate came too late"
        wait_for(lambda: _job_row(settings, job_id).stage_progress >= 1.0, 120, 0.05, "template computed")
        yield


def _resubmit_succeeds(client: Client, settings) -> None:
    # what is checked is that the service takes and finishes a job again: the garment every service test shares
    # (seed 0, sewn once a test run), not one more sew of 15-30 s
    again = client.wait(client.submit(PROMPT, seed=0, until="template").id, timeout_s=300)
    assert again.state == "succeeded", again.error
    assert faults.stored_mismatches(settings, again.id) == {}


def _ended_cleanly(final) -> None:
    """Succeeded, or failed with a reason a user can act on (not a server error)."""
    if final.state != "succeeded":
        assert final.state == "failed" and final.error.code in ("service_unavailable", "attempts_exhausted"), \
            final.error
        assert final.error.message


@pytest.mark.slow
def test_redis_restarted_mid_job(tmp_path, distributed_config, start_worker, live_server):
    redis = faults.PrivateRedis(tmp_path / "redis").start()
    try:
        config = _distributed_private(tmp_path, distributed_config, broker_url=redis.url, redis_url=redis.url,
                                      stage_resend_after_s=3.0)
        settings = make_settings(config)
        start_worker(config, name="redis-faults@test")
        with live_server(settings) as server, Client(server.url) as client:
            job = client.submit(PROMPT, seed=0, until="template")
            with _template_held_at_its_uploads(settings, job.id):
                parse_objects = [a for a in faults.recorded_artifacts(settings, job.id) if a[0].startswith("parse/")]
                redis.restart()  # the broker loses every message it held, the unacknowledged template one included
            final = client.wait(job.id, timeout_s=300)
            _ended_cleanly(final)
            assert faults.stored_mismatches(settings, job.id) == {}
            assert set(parse_objects) <= set(faults.recorded_artifacts(settings, job.id))
            _resubmit_succeeds(client, settings)
    finally:
        redis.stop()


@pytest.fixture(scope="module")
def private_postgres(tmp_path_factory):
    try:
        server = faults.PrivatePostgres(tmp_path_factory.mktemp("pg")).init()
    except FileNotFoundError as exc:
        pytest.skip(f"a private PostgreSQL cannot be made here: {exc}")
    server.start()
    yield server
    server.stop("fast")


@pytest.mark.slow
def test_postgres_restarted_mid_job(tmp_path, distributed_config, private_postgres, start_worker, live_server):
    # the default lease (a minute): the attempt the restart cuts off gives its claim back once the database is up
    # again, so the stage runs again at once rather than when the lease would have run out
    config = _distributed_private(tmp_path, distributed_config, database_url=private_postgres.url)
    settings = make_settings(config)
    start_worker(config, name="pg-faults@test")
    with live_server(settings) as server, Client(server.url) as client:
        job = client.submit(PROMPT, seed=0, until="template")
        with _template_held_at_its_uploads(settings, job.id):
            parse_objects = [a for a in faults.recorded_artifacts(settings, job.id) if a[0].startswith("parse/")]
            private_postgres.restart()  # every connection is cut, the gate's and the held stage's included
        final = client.wait(job.id, timeout_s=300)
        _ended_cleanly(final)
        # given back, the cut-off attempt is not counted (one the lease had to run out on would be)
        assert settings.stage_lease_s >= 60.0 and _attempts(settings, job.id)["template"] == 1
        assert faults.stored_mismatches(settings, job.id) == {}
        assert set(parse_objects) <= set(faults.recorded_artifacts(settings, job.id))
        _resubmit_succeeds(client, settings)


@pytest.mark.slow
def test_s3_restarted_during_an_upload(tmp_path, distributed_config, start_worker, live_server):
    s3 = SeaweedS3(tmp_path / "seaweed")
    s3.start()
    try:
        config = _distributed_private(tmp_path, distributed_config, s3_endpoint_url=s3.endpoint, stage_lease_s=30.0)
        settings = make_settings(config)
        start_worker(config, name="s3-faults@test")
        with live_server(settings) as server, Client(server.url) as client:
            job = client.submit(PROMPT, seed=0, until="template")
            with _template_held_at_its_uploads(settings, job.id):
                parse_objects = faults.recorded_artifacts(settings, job.id)
                s3.stop()  # before the stage's first upload starts
            time.sleep(2.0)  # the uploads meet a dead S3 server (the task retries after 1 s, 2 s, ...)
            s3.start(ports=s3.ports)
            final = client.wait(job.id, timeout_s=300)
            _ended_cleanly(final)
            assert faults.stored_mismatches(settings, job.id) == {}
            assert set(parse_objects) <= set(faults.recorded_artifacts(settings, job.id))
            _resubmit_succeeds(client, settings)
    finally:
        s3.stop()
