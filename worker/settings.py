"""One settings object for the API and the workers, read from ``GARMENTDREAMER_*`` environment variables.

Left unset, every server setting falls back to the embedded default under ``data_dir``: SQLite, a local artifact
folder and Celery's filesystem broker, so one laptop runs the service with no servers at all.
"""

from __future__ import annotations

import json
import os
from functools import lru_cache
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import Field, field_validator
from pydantic_settings import BaseSettings, NoDecode, SettingsConfigDict


class Settings(BaseSettings):
    """Every setting of the service; the README's settings table lists the same names and defaults."""

    model_config = SettingsConfigDict(env_prefix="GARMENTDREAMER_", extra="ignore")

    data_dir: Path = Path("./data")
    """Root of everything the embedded mode stores (database, artifacts, broker folders, work folders)."""

    database_url: str | None = None
    """SQLAlchemy URL of the job records; unset: ``sqlite:///<data_dir>/jobs.sqlite3``."""
    broker_url: str | None = None
    """Celery broker; unset: kombu's filesystem transport under ``<data_dir>/broker`` (no server)."""
    redis_url: str | None = None
    """Redis for live progress fan-out (pub/sub); unset: SSE streams poll the database."""
    redis_key_prefix: str = "garmentdreamer:"
    """Prefix of the progress pub/sub channels."""
    broker_key_prefix: str = ""
    """Redis broker: prefix of every Celery key (isolates deployments sharing one Redis; Flower must match)."""

    store: Literal["local", "s3"] = "local"
    store_dir: Path | None = None
    """Local artifact folder; unset: ``<data_dir>/artifacts``."""
    s3_bucket: str = "garmentdreamer"
    s3_endpoint_url: str | None = None
    """Endpoint the service talks to (e.g. ``http://s3:8333``); unset: AWS."""
    s3_public_endpoint_url: str | None = None
    """Endpoint written into presigned download URLs (what clients can reach); unset: ``s3_endpoint_url``."""
    s3_region: str = "us-east-1"
    s3_access_key_id: str | None = None
    s3_secret_access_key: str | None = None
    s3_presign_expiry_s: int = Field(600, ge=1)
    s3_cors_origins: str = "*"
    """Comma-separated origins whose pages may fetch presigned downloads (the web viewer's site); written to a
    bucket that has no CORS rules yet (browsers refuse a cross-origin fetch without one; AWS buckets have none by
    default); empty: leave the bucket's CORS alone."""

    api_keys: str = ""
    """Comma-separated Bearer keys; empty: no auth, and only loopback clients are served (see allow_anonymous)."""
    allow_anonymous: bool = False
    """Without API keys, also serve clients that are not on loopback (anyone who reaches the port); off, the API
    answers them 403 whichever way it was started (``garmentdreamer serve``, uvicorn, a container)."""
    max_active_jobs_per_key: int = Field(4, ge=1)
    """Queued + running jobs one key may have; more answer 429."""
    rate_limit_per_minute: int = Field(600, ge=1)
    """Requests per key per minute (token bucket, per API process); more answer 429 with Retry-After."""
    max_prompt_chars: int = Field(500, ge=1)
    max_request_bytes: int = Field(32768, ge=1024)
    """Largest request body the API reads; more answers 413 (a job's whole request is a few KiB at most)."""
    max_capture_bytes: int = Field(256 * 1024 * 1024, ge=1024)
    """Largest capture upload (``POST /v1/jobs/capture``, the whole multipart body); more answers 413 naming
    ``capture``. 256 MiB holds about a million Gaussians at SH degree 3 (248 bytes each in a 3DGS PLY)."""
    max_heavy_jobs_per_key: int = Field(2, ge=0)
    """Queued + running ``high`` or drape jobs one key may have; more answer 429 naming ``preset`` or
    ``options.drape`` (0: this deployment takes none)."""
    max_job_compute_s: float = Field(3600.0, gt=0)
    """Largest estimated compute of one job (``worker.estimates``: preset, stages, drape frames x garment size);
    a bigger job is refused with 422 naming the option that costs most."""

    scheduler: Literal["fair", "fifo"] = "fair"
    """Which queued stage a free worker slot takes: ``fair`` (``worker.schedule``: light lanes first, round robin
    among keys, started jobs first) or ``fifo`` (the broker's order of the stage messages, as before)."""
    lane_aging_s: float = Field(300.0, gt=0)
    """Fair scheduler: a queued stage moves up one lane (high -> standard -> draft) per this many seconds waited,
    so a stream of light jobs cannot starve a heavy one."""

    stage_soft_time_limit_s: int = Field(3600, ge=1)
    """A stage running longer is stopped and the job fails with ``time_limit``."""
    stage_hard_time_limit_s: int = Field(3660, ge=1)
    """The worker child is killed past this (a stage that ignores the soft limit)."""
    stage_time_limits_s: dict[str, int] = {}
    """Per-stage soft limits (JSON, e.g. ``{"deform": 7200}``); the hard limit is 60 s more."""
    stage_lease_s: float = Field(60.0, gt=0)
    """A running stage renews its lease every lease/4; one not renewed for this long is re-queued."""
    max_stage_attempts: int = Field(3, ge=1)
    """A stage started this many times without finishing fails the job (``attempts_exhausted``)."""
    stage_resend_after_s: float = Field(120.0, gt=0)
    """A stage queued this long is sent again when its queue's broker holds fewer messages than queued stages (a
    message lost between a commit and its send: a worker or the API died there, or the broker was down)."""
    unserved_fail_after_s: float = Field(900.0, gt=0)
    """A job whose next stage waited this long on a queue that no live worker serves fails (``no_worker``)."""
    job_retention_s: float = Field(0.0, ge=0)
    """An ended job (succeeded, failed, canceled) older than this, counted from its end, expires: its artifacts are
    removed and its record kept as ``expired`` (done by the workers' sweepers); 0 keeps every job until it is
    deleted (``DELETE /v1/jobs/{id}``)."""
    webhook_secrets: Annotated[dict[str, str], NoDecode] = {}
    """Webhook signing secret per API key (JSON, ``{"<API key>": "<secret>"}``; ``anonymous`` is the keyless
    mode's entry): a job may name a ``callback_url`` only when its key has one."""
    webhook_allow_private: bool = False
    """Let callback URLs point at loopback, private or link-local addresses (tests, a receiver on this network);
    off, such a URL answers 422 at submit and a delivery whose host came to resolve to one is refused."""
    webhook_max_attempts: int = Field(6, ge=1)
    """POSTs of one webhook before it is given up (a 2xx answer ends them)."""
    webhook_retry_s: float = Field(10.0, gt=0)
    """Wait before the second POST of a webhook; doubled before each further one."""
    webhook_timeout_s: float = Field(5.0, gt=0)
    """How long one POST may take."""
    broker_visibility_timeout_s: int = Field(7200, ge=1)
    """Redis: an unacknowledged task is redelivered after this; keep it above the hard time limit."""

    @field_validator("webhook_secrets", mode="before")
    @classmethod
    def _secrets_json(cls, value: Any) -> Any:
        """JSON text from the environment; empty (what docker-compose passes for an unset variable) is ``{}``."""
        if not isinstance(value, str):
            return value
        if not value.strip():
            return {}
        try:
            return json.loads(value)
        except json.JSONDecodeError:
            raise ValueError('expected a JSON object {"<API key>": "<signing secret>"}') from None

    web_dir: Path = Path("web")
    three_dir: Path = Path("node_modules/three")
    spark_dir: Path = Path("node_modules/@sparkjsdev/spark/dist")
    """The Gaussian-splat renderer for three.js (npm ``@sparkjsdev/spark``, pinned in package.json)."""

    def resolved_database_url(self) -> str:
        if self.database_url:
            return self.database_url
        return _sqlite_url(self.data_dir, None if self.data_dir.is_absolute() else os.getcwd())

    def resolved_broker_url(self) -> str:
        return self.broker_url or "filesystem://"

    def resolved_store_dir(self) -> Path:
        return (self.store_dir or self.data_dir / "artifacts").resolve()

    def broker_dir(self) -> Path:
        return (self.data_dir / "broker").resolve()

    def work_dir(self) -> Path:
        return (self.data_dir / "work").resolve()

    def api_key_list(self) -> list[str]:
        return [key.strip() for key in self.api_keys.split(",") if key.strip()]

    def soft_limit_s(self, stage: str) -> int:
        return self.stage_time_limits_s.get(stage, self.stage_soft_time_limit_s)

    def hard_limit_s(self, stage: str) -> int:
        if stage in self.stage_time_limits_s:
            return self.stage_time_limits_s[stage] + 60
        return self.stage_hard_time_limit_s


@lru_cache(maxsize=1)
def get_settings() -> Settings:
    """The process's settings, read once from the environment."""
    return Settings()


@lru_cache(maxsize=32)
def _sqlite_url(data_dir: Path, cwd: str | None) -> str:
    # resolving the folder is a system call per part, and every request asks for the URL (several times a submit);
    # a relative folder is remembered per working directory
    return f"sqlite:///{(data_dir / 'jobs.sqlite3').resolve()}"
