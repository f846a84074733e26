"""Run one stage of one job: claim it, fill a fresh folder from the store, run it, upload, record, hand on.

Only ids and names come in, so any worker can run any stage; a stage whose worker dies keeps its lease until it
runs out (or the same worker name starts again) and is then queued once more (``requeue_orphans``).
"""

from __future__ import annotations

import logging
import mimetypes
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sqlalchemy import func, select, update
from sqlalchemy.exc import OperationalError, SQLAlchemyError

from pipeline.errors import PipelineError, StageCanceled
from pipeline.registry import get_stage
from pipeline.runner import METRICS_FILE, run_one_stage
from pipeline.stage import JobParams
from worker import jobs, retention
from worker.db import GONE_STATES, Artifact, Job, JobEvent, StageRun, as_utc, session_scope, utcnow
from worker.notify import notify_job
from worker.sweep import served_queues
from worker.settings import Settings
from worker.store import ArtifactExists, ArtifactStore, StoredObject, StoreUnavailable, artifact_key

log = logging.getLogger(__name__)

PROGRESS_DB_INTERVAL_S = 0.2
PROGRESS_EVENT_INTERVAL_S = 0.5
PROGRESS_EVENT_STEP = 0.05
CANCEL_POLL_S = 0.5
CANCEL_GRACE_S = 2.0
RELEASE_PAUSES_S = (0.0, 0.5, 1.0, 2.0, 4.0)
"""Waits before each try to give a claim back after a transient error (7.5 s in all)."""


class TransientError(Exception):
    """The store, database or broker failed in a way worth retrying."""


class StaleAttempt(Exception):
    """This attempt lost its claim: another attempt holds (or finished) the stage, so it must not store outputs."""


@dataclass
class _LiveState:
    lost_claim: bool = False
    canceled: bool = False
    timed_out: bool = False
    running: bool = True


def _content_type(file: str) -> str:
    if file.endswith(".glb"):
        return "model/gltf-binary"
    if file.endswith(".ply"):
        return "application/octet-stream"
    return mimetypes.guess_type(file)[0] or "application/octet-stream"


def _commit_and_notify(settings: Settings, job_id: str) -> None:
    with session_scope(settings.resolved_database_url()) as session:
        last = session.scalar(select(JobEvent.id).where(JobEvent.job_id == job_id)
                              .order_by(JobEvent.id.desc()).limit(1))
    notify_job(settings, job_id, last or 0)


class StageExecution:
    """One attempt at one stage; ``run()`` returns the next stage to enqueue (or None)."""

    def __init__(self, settings: Settings, store: ArtifactStore, job_id: str, stage_name: str, worker: str,
                 *, lease_keeper: bool = False) -> None:
        self.settings = settings
        self.db_url = settings.resolved_database_url()
        self.store = store
        self.job_id = job_id
        self.stage = get_stage(stage_name)
        self.worker = worker
        self.live = _LiveState()
        self.lease_keeper = lease_keeper
        """Also renew the lease from a process of its own (``worker.lease_keeper``): what worker tasks do. A test
        that runs a stage in its own process leaves it out (no sweeper races it; ~0.7 s of CPU a stage saved)."""
        self.claim: jobs.Claim | None = None
        """Set once this attempt holds the stage; None: it was not ours to run (taken, finished or ended)."""
        self._last_db_progress = 0.0
        self._last_event_at = 0.0
        self._last_event_fraction = -1.0
        self._last_cancel_poll = 0.0
        self._preview_count = 0
        self._workdir: Path | None = None
        self._soft_limit_s = settings.soft_limit_s(stage_name)
        self._started = time.monotonic()

    # ---- lifecycle -------------------------------------------------------------------------------------------

    def run(self) -> str | None:
        claim = self._claim()
        if claim is None:
            return None
        self.claim = claim
        keeper = _start_lease_keeper(self.db_url, claim, self.settings.stage_lease_s) if self.lease_keeper else None
        heartbeat = threading.Thread(target=self._heartbeat, name=f"lease-{self.job_id[:8]}", daemon=True)
        heartbeat.start()
        try:
            return self._run_claimed()
        finally:
            self.live.running = False
            _stop_lease_keeper(keeper)
            if self._workdir is not None:
                shutil.rmtree(self._workdir, ignore_errors=True)

    def _claim(self) -> jobs.Claim | None:
        try:
            with session_scope(self.db_url) as session:
                claim = jobs.claim_stage(session, self.job_id, self.stage.name, worker=self.worker,
                                         lease_s=self.settings.stage_lease_s)
                if claim is not None and claim.attempt > self.settings.max_stage_attempts:
                    jobs.end_stage(session, claim, state="failed", code="attempts_exhausted",
                                   message=f"stage {self.stage.name!r} was started {claim.attempt - 1} times "
                                           "without finishing (its worker died or was killed each time)")
                    claim = None
        except OperationalError as exc:
            raise TransientError(str(exc)) from exc
        _commit_and_notify(self.settings, self.job_id)
        return claim

    def _run_claimed(self) -> str | None:
        from celery.exceptions import SoftTimeLimitExceeded

        try:
            params = self._params()
            self._preview_count = self._recorded_previews()
            self._workdir = Path(tempfile.mkdtemp(prefix=f"{self.job_id[:8]}-{self.stage.name}-",
                                                  dir=self._ensure_work_root()))
            self._fetch_inputs(self._workdir)
            self._started = time.monotonic()
            result = run_one_stage(self.stage, self._workdir, params, on_event=self._on_event,
                                   is_canceled=self._is_canceled)
            if self.live.lost_claim:
                return None
            if self._over_time():  # the soft-limit signal can land in library code that swallows it
                raise SoftTimeLimitExceeded()
            recorded = self._upload(self._workdir, result.files)
            return self._finish(recorded)
        except StaleAttempt:
            log.warning("stage %s of job %s: attempt %s lost its claim; its outputs are not stored",
                        self.stage.name, self.job_id, self.claim.attempt)
            return None
        except (StoreUnavailable, OperationalError) as exc:
            self._release()
            raise TransientError(str(exc)) from exc
        except (StageCanceled, SoftTimeLimitExceeded) as exc:
            if self.live.lost_claim:
                return None
            if self.live.canceled and not self.live.timed_out:
                self._end("canceled", "canceled", "canceled by the caller")
            else:
                limit = self.settings.soft_limit_s(self.stage.name)
                self._end("failed", "time_limit", f"stage {self.stage.name!r} ran past its {limit} s limit")
            return None
        except PipelineError as exc:
            self._end("failed", exc.code, exc.message)
            return None
        except Exception:  # a bug in a stage must fail the job visibly, not hang it
            log.exception("stage %s of job %s crashed", self.stage.name, self.job_id)
            # the exception's text is for the log: it can name server paths, hosts and library internals
            self._end("failed", "internal_error",
                      f"stage {self.stage.name!r} failed on a server error; the worker log has the details")
            return None

    def _ensure_work_root(self) -> Path:
        root = self.settings.work_dir()
        root.mkdir(parents=True, exist_ok=True)
        return root

    def _params(self) -> JobParams:
        with session_scope(self.db_url) as session:
            job = jobs.job_by_id(session, self.job_id)
            return JobParams.from_dict(job.params)

    # ---- inputs and outputs ----------------------------------------------------------------------------------

    def _fetch_inputs(self, workdir: Path) -> None:
        """Each input file from the latest earlier stage of this job that wrote it (metrics.json too), or else
        from the job's own inputs (``input/``: an uploaded capture), which come before every stage."""
        wanted = (*self.stage.inputs, *self.stage.optional_inputs, METRICS_FILE)
        with session_scope(self.db_url) as session:
            job = jobs.job_by_id(session, self.job_id)
            earlier = [jobs.JOB_INPUT_STAGE, *job.plan[: job.plan.index(self.stage.name)]]
            rows = session.scalars(
                select(Artifact).where(Artifact.job_id == self.job_id, Artifact.preview.is_(False),
                                       Artifact.file.in_(wanted), Artifact.stage.in_(earlier))
            ).all()
        latest: dict[str, Artifact] = {}
        for row in rows:
            current = latest.get(row.file)
            if current is None or earlier.index(row.stage) > earlier.index(current.stage):
                latest[row.file] = row
        for file, row in latest.items():
            self.store.download(row.key, workdir / file)

    def _recorded_previews(self) -> int:
        """Previews earlier attempts of this stage recorded: this attempt's numbering goes on after them."""
        with session_scope(self.db_url) as session:
            return int(session.scalar(
                select(func.count()).select_from(Artifact)
                .where(Artifact.job_id == self.job_id, Artifact.stage == self.stage.name, Artifact.preview.is_(True))
            ) or 0)

    def _key_recorded(self, key: str) -> bool:
        with session_scope(self.db_url) as session:
            return session.scalar(select(Artifact.id).where(Artifact.key == key).limit(1)) is not None

    def _put(self, file: str, path: Path) -> StoredObject:
        """Store ``path`` as ``<stage>/<file>`` without ever writing over a stored object.

        The key is taken: if a job record names it, the attempt that recorded it won and this one is stale; if
        none does, an attempt died between storing and recording it, and this attempt's object goes beside it
        under a key of its own (``<claim token>-<file>``), so what was stored is never replaced.
        """
        key = artifact_key(self.job_id, self.stage.name, file)
        try:
            return self.store.put_file(key, path)
        except ArtifactExists:
            if self._key_recorded(key):
                self.live.lost_claim = True
                raise StaleAttempt(key) from None
            own = artifact_key(self.job_id, self.stage.name, f"{self.claim.token[:12]}-{file}")
            return self.store.put_file(own, path)

    def _still_holds(self) -> bool:
        with session_scope(self.db_url) as session:
            return jobs.renew_lease(session, self.claim, self.settings.stage_lease_s)

    def _upload(self, workdir: Path, files: tuple[str, ...]) -> list[dict[str, Any]]:
        if not self._still_holds():  # a stale attempt stores nothing (a new attempt may be running already)
            self.live.lost_claim = True
            raise StaleAttempt(self.stage.name)
        recorded = []
        for file in files:
            stored = self._put(file, workdir / file)
            recorded.append(dict(stage=self.stage.name, file=file, name=f"{self.stage.name}/{file}", key=stored.key,
                                 size_bytes=stored.size_bytes, sha256=stored.sha256,
                                 content_type=_content_type(file), preview=False))
        return recorded

    def _finish(self, recorded: list[dict[str, Any]]) -> str | None:
        served = served_queues(self.settings)
        with session_scope(self.db_url) as session:
            gone = self._job_gone(session)
            next_stage = None if gone else self._record_and_finish(session, recorded, served)
        if gone:
            self._drop_uploads()
            return None
        _commit_and_notify(self.settings, self.job_id)
        return next_stage

    def _record_and_finish(self, session, recorded: list[dict[str, Any]], served: set[str]) -> str | None:
        run = session.scalar(select(StageRun).where(StageRun.job_id == self.job_id,
                                                    StageRun.stage == self.stage.name))
        seconds = (utcnow() - as_utc(run.started_at)).total_seconds()
        if run.claim_token != self.claim.token:
            return None
        for row in recorded:
            jobs.record_artifact(session, self.job_id, **row)
        return jobs.finish_stage(session, self.claim, seconds=seconds, files=[row["file"] for row in recorded],
                                 served_queues=served)

    def _job_gone(self, session) -> bool:
        """Locks the job row, so a delete or an expiry came either before (this attempt keeps nothing) or after
        this transaction has recorded what it stored (the removal takes that too)."""
        job = jobs.lock_job(session, self.job_id)
        return job is None or job.state in GONE_STATES

    def _drop_uploads(self) -> None:
        log.warning("job %s was deleted or expired while stage %s ran; what it stored is removed",
                    self.job_id, self.stage.name)
        retention.remove_objects(self.settings, self.store, self.job_id)

    def _end(self, state: str, code: str, message: str) -> None:
        with session_scope(self.db_url) as session:
            jobs.end_stage(session, self.claim, state=state, code=code, message=message)
        _commit_and_notify(self.settings, self.job_id)

    def _release(self) -> None:
        # Given back, the stage is the task's retry's to take at once. When the database itself went away (a
        # restart takes seconds) the first tries fail; past the last one the lease runs out and the sweeper
        # re-queues the stage, which costs the job the lease's length (a minute by default).
        for pause_s in RELEASE_PAUSES_S:
            time.sleep(pause_s)
            try:
                with session_scope(self.db_url) as session:
                    jobs.release_claim(session, self.claim)
                return
            except OperationalError:
                continue

    # ---- live channels ---------------------------------------------------------------------------------------

    def _on_event(self, event: dict[str, Any]) -> None:
        if event["type"] == "progress":
            self._on_progress(float(event["progress"]), str(event.get("message", "")))
        elif event["type"] == "preview":
            self._on_preview(str(event["artifact"]))

    def _on_progress(self, fraction: float, message: str) -> None:
        """Record progress; best-effort: a failed write is skipped (the next report retries), never the stage."""
        now = time.monotonic()
        if now - self._last_db_progress < PROGRESS_DB_INTERVAL_S and fraction < 1.0:
            return
        self._last_db_progress = now
        store_event = (
            fraction >= 1.0
            or now - self._last_event_at >= PROGRESS_EVENT_INTERVAL_S
            or fraction - self._last_event_fraction >= PROGRESS_EVENT_STEP
        )
        try:
            with session_scope(self.db_url) as session:
                jobs.record_progress(session, self.claim, fraction, message, store_event)
            if store_event:
                self._last_event_at, self._last_event_fraction = now, fraction
                _commit_and_notify(self.settings, self.job_id)
        except SQLAlchemyError as exc:
            log.warning("progress of stage %s of job %s not recorded: %s", self.stage.name, self.job_id, exc)

    def _on_preview(self, file: str) -> None:
        """Store a snapshot of a preview file now (``<stage>/preview-<n>-<file>``) so a viewer can show it.

        Best-effort: a preview that cannot be stored or recorded is skipped; the stage goes on.
        """
        self._preview_count += 1
        snapshot = f"preview-{self._preview_count}-{file}"
        name = f"{self.stage.name}/{snapshot}"
        try:
            stored = self._put(snapshot, self._workdir / file)
            with session_scope(self.db_url) as session:
                gone = self._job_gone(session)
                if not gone:
                    self._record_preview(session, stored, snapshot, name, file)
            if gone:
                self.live.canceled = True  # the stage stops at its next progress check
                self._drop_uploads()
                return
            _commit_and_notify(self.settings, self.job_id)
        except StaleAttempt:
            return  # lost_claim is set: the stage stops at its next progress check
        except (StoreUnavailable, SQLAlchemyError, OSError) as exc:
            log.warning("preview %s of job %s not stored: %s", name, self.job_id, exc)

    def _record_preview(self, session, stored: StoredObject, snapshot: str, name: str, file: str) -> None:
        jobs.record_artifact(session, self.job_id, stage=self.stage.name, file=snapshot, name=name, key=stored.key,
                             size_bytes=stored.size_bytes, sha256=stored.sha256, content_type=_content_type(file),
                             preview=True)
        job = jobs.job_by_id(session, self.job_id)
        jobs.add_event(session, job, "preview", stage=self.stage.name, artifact=name, file=file,
                       progress=round(job.progress, 4))

    def _over_time(self) -> bool:
        if time.monotonic() - self._started > self._soft_limit_s:
            self.live.timed_out = True
        return self.live.timed_out

    def _is_canceled(self) -> bool:
        """Checked at every progress report: cancel, a lost lease, or the stage's time limit stop it."""
        if self.live.canceled or self.live.lost_claim or self._over_time():
            return True
        now = time.monotonic()
        if now - self._last_cancel_poll >= CANCEL_POLL_S:
            self._last_cancel_poll = now
            try:
                with session_scope(self.db_url) as session:
                    self.live.canceled = jobs.is_canceled(session, self.job_id)
            except SQLAlchemyError:
                pass  # the heartbeat reads it too; a database hiccup must not stop the stage
        return self.live.canceled

    def _heartbeat(self) -> None:
        """Renew the lease; on cancel, give the stage a grace period, then interrupt it (prefork children only)."""
        interval = min(self.settings.stage_lease_s / 4, CANCEL_POLL_S * 2)
        last_renew = 0.0
        canceled_at: float | None = None
        while self.live.running:
            time.sleep(interval)
            if not self.live.running:
                return
            try:
                with session_scope(self.db_url) as session:
                    if time.monotonic() - last_renew >= self.settings.stage_lease_s / 4:
                        if not jobs.renew_lease(session, self.claim, self.settings.stage_lease_s):
                            self.live.lost_claim = True
                        last_renew = time.monotonic()
                    if jobs.is_canceled(session, self.job_id):
                        self.live.canceled = True
            except OperationalError:
                continue
            # The stage's own soft limit: a worker slot may run any stage, so the Celery task's limit is the
            # longest stage's, and a stage that never reports progress is stopped from here.
            if self.live.canceled or self.live.lost_claim or self._over_time():
                canceled_at = canceled_at or time.monotonic()
                if time.monotonic() - canceled_at >= CANCEL_GRACE_S:
                    _interrupt_main_thread()
                    return


def _start_lease_keeper(db_url: str, claim: jobs.Claim, lease_s: float) -> subprocess.Popen | None:
    """The attempt's lease renewed from a process of its own (``worker.lease_keeper``: a stage holding the GIL
    starves the heartbeat thread). None if it cannot start: the heartbeat thread still renews."""
    from worker.lease_keeper import URL_VARIABLE

    try:
        return subprocess.Popen(
            [sys.executable, "-m", "worker.lease_keeper", claim.job_id, claim.stage, claim.token, str(lease_s),
             str(os.getpid())],
            stdin=subprocess.PIPE, env={**os.environ, URL_VARIABLE: db_url}, cwd=Path(__file__).resolve().parents[1],
        )
    except OSError:
        log.exception("lease keeper of stage %s of job %s not started", claim.stage, claim.job_id)
        return None


def _stop_lease_keeper(keeper: subprocess.Popen | None) -> None:
    """Close its pipe (it stops within one renewal interval's select) and reap it."""
    if keeper is None:
        return
    try:
        keeper.stdin.close()
        keeper.wait(timeout=5)
    except (OSError, subprocess.TimeoutExpired):
        keeper.kill()
        keeper.wait()


def _interrupt_main_thread() -> None:
    # In a Celery prefork child SIGUSR1 is the soft-time-limit signal: it raises SoftTimeLimitExceeded in the
    # stage's thread even when the stage never reports progress. Elsewhere (eager tests) there is no such handler.
    handler = signal.getsignal(signal.SIGUSR1)
    if callable(handler):
        os.kill(os.getpid(), signal.SIGUSR1)


def give_up_stage(settings: Settings, job_id: str, stage: str, exc: Exception) -> None:
    """Retries ran out on transient errors (store, database, broker): fail the job rather than leave it queued."""
    log.error("job %s stage %s: giving up after its retries: %s", job_id, stage, exc)  # hosts stay in the log
    with session_scope(settings.resolved_database_url()) as session:
        jobs.fail_queued_stage(session, job_id, stage, code="service_unavailable",
                               message=f"stage {stage!r}: the store, database or broker stayed unreachable through "
                                       "every retry; resubmit the job later")
    _commit_and_notify(settings, job_id)


def requeue_orphans(settings: Settings, *, worker: str | None = None) -> list[tuple[str, str]]:
    """Put back in the queue every running stage whose worker is gone; returns (job id, stage) to send.

    A stage is orphaned when its lease ran out, or when ``worker`` (this worker's name, just started) held it:
    a worker name runs once at a time, so its old claims died with it. An orphan that started longer ago than
    its hard time limit was killed by that limit (Celery acknowledges such a task): the job fails instead.
    """
    import datetime as dt

    url = settings.resolved_database_url()
    now = utcnow()
    requeued: list[tuple[str, str]] = []
    with session_scope(url) as session:
        runs = session.scalars(
            select(StageRun).join(Job, Job.id == StageRun.job_id)
            .where(StageRun.state == "running", Job.state.in_(("queued", "running")))
        ).all()
    for run in runs:
        expired = run.lease_expires_at is not None and as_utc(run.lease_expires_at) < now
        if not (expired or (worker is not None and run.worker == worker)):
            continue
        # One orphan per transaction, its job row locked first as every writer does. A run row someone else holds
        # locked (its worker recording its finish this moment, a claim) is skipped until the next sweep: waiting
        # for it while holding the job row would stall that job's progress writes (the fault campaign's gate
        # found it: the stage's progress waited on the sweeper, the sweeper on the run row).
        with session_scope(url) as session:
            jobs.lock_job(session, run.job_id)
            held = session.scalar(
                select(StageRun.id).where(StageRun.id == run.id, StageRun.claim_token == run.claim_token,
                                          StageRun.state == "running").with_for_update(skip_locked=True))
            if held is None:
                continue
            hard_limit_s = settings.hard_limit_s(run.stage)
            if run.started_at is not None and as_utc(run.started_at) + dt.timedelta(seconds=hard_limit_s) < now:
                claim = jobs.Claim(job_id=run.job_id, stage=run.stage, token=run.claim_token or "",
                                   attempt=run.attempts)
                jobs.end_stage(session, claim, state="failed", code="time_limit",
                               message=f"stage {run.stage!r} ran past its {hard_limit_s} s hard limit")
                continue
            jobs.touch_job(session, run.job_id)
            session.execute(
                update(StageRun).where(StageRun.id == run.id)
                .values(state="queued", claim_token=None, lease_expires_at=None, queued_at=utcnow())
            )
            requeued.append((run.job_id, run.stage))
    return requeued
