"""The app factory: ``uvicorn --factory api.main:create_app`` (settings from ``GARMENTDREAMER_*``)."""

from __future__ import annotations

import logging
from pathlib import Path

from fastapi import FastAPI, HTTPException, Request
from starlette.exceptions import HTTPException as StarletteHTTPException
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from fastapi.staticfiles import StaticFiles

from api.body_limit import BodyLimitMiddleware, PathLimit
from api.job_cache import JobBodyCache
from api.ratelimit import RedisWindows, TokenBuckets
from api.request_id import RequestIdMiddleware, install_request_id_logging
from api.server_errors import ServerErrorMiddleware
from api.routes import artifacts, choices, events, health, jobs as jobs_routes
from pipeline.errors import InvalidInput
from worker import jobs
from worker.celery_config import make_celery, stage_task_name
from worker.db import session_scope
from worker.notify import notify_job
from worker.settings import Settings, get_settings
from worker.store import make_store
from worker.wal_checkpoint import WalCheckpointer

log = logging.getLogger(__name__)

ENQUEUE_RETRY_POLICY = {"max_retries": 3, "interval_start": 0.2, "interval_step": 0.5, "interval_max": 1.0}


def _field_of(loc: tuple) -> str:
    # Only the first element says where the value came from; a field may itself be called "body" (options.body).
    parts = [str(p) for p in (loc[1:] if loc and loc[0] in ("body", "query", "path", "header") else loc)]
    return ".".join(parts) or "body"


def _validation_error(_request: Request, exc: RequestValidationError) -> JSONResponse:
    errors = exc.errors()
    first = errors[0] if errors else {"loc": ("body",), "msg": "invalid request"}
    field = _field_of(tuple(first.get("loc", ())))
    message = f"{field}: {str(first.get('msg', 'invalid value')).removeprefix('Value error, ')}"
    if first.get("type") == "extra_forbidden":
        message = f"{field}: unknown field (not one this endpoint takes)"
    detail = [{"loc": list(e.get("loc", ())), "msg": str(e.get("msg", "")).removeprefix("Value error, "),
               "type": e.get("type")} for e in errors]
    return JSONResponse(status_code=422,
                        content={"error": {"code": "invalid_input", "field": field, "message": message},
                                 "detail": detail})


def _invalid_input(_request: Request, exc: InvalidInput) -> JSONResponse:
    field = exc.field or "body"
    return JSONResponse(status_code=422, content={
        "error": {"code": exc.code, "field": field, "message": exc.message},
        "detail": [{"loc": ["body", *field.split(".")], "msg": exc.message, "type": "value_error"}],
    })


HTTP_CODES = {404: "not_found", 405: "method_not_allowed", 413: "request_too_large"}
"""Error codes of the HTTP errors Starlette raises itself (an unknown path or method)."""


FASTAPI_UNPARSABLE_BODY = "There was an error parsing the body"
"""FastAPI's 400 for a body it cannot decode (not UTF-8, say): answered as the 422 every other bad body gets."""


def _http_error(_request: Request, exc: StarletteHTTPException) -> JSONResponse:
    if exc.status_code == 400 and exc.detail == FASTAPI_UNPARSABLE_BODY:
        message = "body: expected a JSON object in UTF-8"
        return JSONResponse(status_code=422, content={
            "error": {"code": "invalid_input", "field": "body", "message": message},
            "detail": [{"loc": ["body"], "msg": message, "type": "json_invalid"}]})
    if isinstance(exc.detail, dict):
        detail = exc.detail
    else:
        detail = {"code": HTTP_CODES.get(exc.status_code, "http_error"), "message": str(exc.detail)}
    return JSONResponse(status_code=exc.status_code, content={"error": detail}, headers=exc.headers)


class OptionalStaticFiles(StaticFiles):
    """Static files from a folder that may not exist (yet): missing, every path is a 404."""

    async def __call__(self, scope, receive, send) -> None:
        if scope["type"] == "http" and not Path(self.directory).is_dir():
            await JSONResponse({"error": {"code": "not_found", "message": "not found"}}, status_code=404)(
                scope, receive, send)
            return
        await super().__call__(scope, receive, send)


def _mount_static(app: FastAPI, settings: Settings) -> None:
    """The viewer at ``/``, three.js at ``/vendor/three/`` and Spark (splats) at ``/vendor/spark/``; a missing folder
    serves nothing (404), no crash."""
    app.mount("/vendor/three", OptionalStaticFiles(directory=Path(settings.three_dir), check_dir=False), name="three")
    app.mount("/vendor/spark", OptionalStaticFiles(directory=Path(settings.spark_dir), check_dir=False), name="spark")
    app.mount("/", OptionalStaticFiles(directory=Path(settings.web_dir), html=True, check_dir=False), name="web")


def create_app(settings: Settings | None = None) -> FastAPI:
    """The API with its stores, broker connection and limits built from ``settings``."""
    settings = settings or get_settings()
    app = FastAPI(
        title="GarmentDreamer",
        version="1",
        description="Text prompt -> wearable, simulation-ready, textured 3D garment, as queued jobs.",
    )
    app.state.settings = settings
    app.state.store = make_store(settings)
    app.state.celery = make_celery(settings)
    app.state.rate_buckets = (
        RedisWindows(settings.redis_url, settings.redis_key_prefix, settings.rate_limit_per_minute)
        if settings.redis_url else TokenBuckets(settings.rate_limit_per_minute)
    )
    app.state.metrics_registry = health.metrics_registry(settings)
    app.state.job_cache = JobBodyCache(settings.resolved_database_url())
    # On SQLite no request's commit copies the write-ahead log back: a thread does (worker.wal_checkpoint). Event
    # handlers, not a lifespan: with a lifespan Starlette drops every other startup/shutdown handler, and
    # `garmentdreamer serve` adds its own (the URL it prints, the worker it stops).
    checkpointer = WalCheckpointer(settings.resolved_database_url())
    app.router.add_event_handler("startup", checkpointer.start)
    app.router.add_event_handler("shutdown", checkpointer.stop)

    def enqueue(job_id: str, stage: str) -> None:
        try:
            app.state.celery.send_task(stage_task_name(stage), args=[job_id], retry=True,
                                       retry_policy=ENQUEUE_RETRY_POLICY)
        except Exception as exc:
            log.exception("could not enqueue job %s", job_id)
            with session_scope(settings.resolved_database_url()) as session:
                job = jobs.job_by_id(session, job_id)
                jobs.fail_job(session, job, code="broker_unavailable",
                              message="could not queue the job: the job queue was unreachable", stage=stage)
                # the caller was told 503: a retry with the same Idempotency-Key must queue a new job, not replay
                # this one, which never ran
                job.idempotency_key = None
            raise HTTPException(status_code=503, detail={"code": "broker_unavailable",
                                                         "message": "the job queue is unreachable; retry later"},
                                headers={"Retry-After": "5"}) from None
        notify_job(settings, job_id, 0)

    app.state.enqueue = enqueue
    app.state.notify = lambda job_id: notify_job(settings, job_id, 0)

    app.add_exception_handler(RequestValidationError, _validation_error)
    app.add_exception_handler(InvalidInput, _invalid_input)
    app.add_exception_handler(StarletteHTTPException, _http_error)
    capture_limit = PathLimit(settings.max_capture_bytes, "GARMENTDREAMER_MAX_CAPTURE_BYTES", "capture")
    app.add_middleware(BodyLimitMiddleware, max_bytes=settings.max_request_bytes,
                       larger={jobs_routes.CAPTURE_ROUTE: capture_limit})
    app.add_middleware(ServerErrorMiddleware)
    app.add_middleware(RequestIdMiddleware)  # added last: the outermost, so even a 413 carries the request id
    install_request_id_logging()
    app.include_router(health.router)
    app.include_router(jobs_routes.router)
    app.include_router(events.router)
    app.include_router(artifacts.router)
    app.include_router(choices.router)
    _mount_static(app, settings)
    return app
