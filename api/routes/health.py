"""``/healthz`` (the process answers), ``/readyz`` (database, broker, store reachable), ``/metrics`` (Prometheus)."""

from __future__ import annotations

import logging

from typing import Literal

from fastapi import APIRouter, Request, Response
from fastapi.responses import JSONResponse
from pydantic import BaseModel, Field
from prometheus_client import CONTENT_TYPE_LATEST, CollectorRegistry, generate_latest
from prometheus_client.core import GaugeMetricFamily, SummaryMetricFamily
from sqlalchemy import func, select, text

from api.deps import SettingsDep
from worker.db import JOB_STATES, Job, StageRun, session_scope
from worker.settings import Settings

router = APIRouter(tags=["health"])
log = logging.getLogger(__name__)


@router.get("/healthz")
def healthz() -> dict[str, str]:
    """The API process is up."""
    return {"status": "ok"}


def _check(name: str, fn) -> str:
    """``ok`` or ``error``; why goes to the log, not to the client (it names hosts, ports and library errors)."""
    try:
        fn()
        return "ok"
    except Exception:
        log.warning("readiness check %s failed", name, exc_info=True)
        return "error"


class Readiness(BaseModel):
    ready: bool
    checks: dict[str, Literal["ok", "error"]] = Field(description="database, broker, store: ok or error")


@router.get("/readyz", response_model=Readiness,
            responses={503: {"model": Readiness, "description": "a part does not answer (the log says why)"}})
def readyz(request: Request, settings: SettingsDep) -> JSONResponse:
    """Ready when the database, the broker and the artifact store all answer."""

    def database() -> None:
        with session_scope(settings.resolved_database_url()) as session:
            session.execute(text("SELECT 1"))

    def broker() -> None:
        with request.app.state.celery.connection_for_write() as conn:
            conn.ensure_connection(max_retries=1, timeout=2)

    checks = {"database": _check("database", database), "broker": _check("broker", broker),
              "store": _check("store", request.app.state.store.check)}
    ready = all(v == "ok" for v in checks.values())
    return JSONResponse({"ready": ready, "checks": checks}, status_code=200 if ready else 503)


class JobRecordsCollector:
    """Figures read from the job records at scrape time, so every API process reports the same numbers."""

    def __init__(self, settings: Settings) -> None:
        self.settings = settings

    def collect(self):
        with session_scope(self.settings.resolved_database_url()) as session:
            by_state = dict(session.execute(select(Job.state, func.count()).group_by(Job.state)).all())
            depth = dict(session.execute(select(StageRun.queue, func.count()).where(StageRun.state == "queued")
                                         .group_by(StageRun.queue)).all())
            durations = session.execute(
                select(StageRun.stage, func.count(), func.sum(StageRun.seconds))
                .where(StageRun.state == "succeeded").group_by(StageRun.stage)
            ).all()
        jobs_gauge = GaugeMetricFamily("garmentdreamer_jobs", "Jobs by state", labels=["state"])
        for state in JOB_STATES:
            jobs_gauge.add_metric([state], by_state.get(state, 0))
        yield jobs_gauge
        depth_gauge = GaugeMetricFamily("garmentdreamer_queue_depth", "Stage tasks waiting, by queue",
                                        labels=["queue"])
        for queue in sorted({"cpu", "gpu", *depth}):
            depth_gauge.add_metric([queue], depth.get(queue, 0))
        yield depth_gauge
        summary = SummaryMetricFamily("garmentdreamer_stage_duration_seconds", "Wall time of finished stages",
                                      labels=["stage"])
        for stage, count, total in durations:
            summary.add_metric([stage], count_value=count, sum_value=float(total or 0.0))
        yield summary


@router.get("/metrics", response_class=Response, responses={200: {
    "description": "Prometheus text exposition", "content": {CONTENT_TYPE_LATEST: {"schema": {"type": "string"}}}}})
def metrics(request: Request) -> Response:
    """Prometheus text: jobs by state, queue depth, stage durations."""
    return Response(generate_latest(request.app.state.metrics_registry), media_type=CONTENT_TYPE_LATEST)


def metrics_registry(settings: Settings) -> CollectorRegistry:
    registry = CollectorRegistry(auto_describe=False)
    registry.register(JobRecordsCollector(settings))
    return registry
