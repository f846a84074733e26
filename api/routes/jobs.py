"""``/v1/jobs``: submit, read, list and cancel jobs."""

from __future__ import annotations

import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Annotated

from fastapi import APIRouter, BackgroundTasks, File, Form, Header, HTTPException, Query, Request, Response, UploadFile
from fastapi.concurrency import run_in_threadpool
from pydantic import ValidationError
from sqlalchemy.exc import IntegrityError

from api.deps import OwnerDep, SessionDep, SettingsDep, StoreDep
from api.job_cache import JobBodyCache
from api.limits import check_compute, check_heavy, check_plugins
from api.presenters import job_public
from api.ratelimit import retry_after_header
from api.openapi import CALLER_ERRORS, error_responses
from api.schemas import JobCreate, JobPage, JobPublic, JobState
from pipeline.drape.options import parse_drape_options
from pipeline.errors import InvalidInput
from pipeline.presets import DEFAULT_PRESET
from pipeline.stage import JobParams
from worker import jobs, retention, webhooks
from worker.db import session_scope

router = APIRouter(prefix="/v1/jobs", tags=["jobs"])

ACTIVE_LIMIT_RETRY_S = 10
NOT_FOUND = {"code": "not_found", "message": "no such job"}


def owned_job_or_404(session, job_id: str, owner: str):
    job = jobs.get_owned_job(session, job_id, owner)
    if job is None:
        raise HTTPException(status_code=404, detail=NOT_FOUND)
    return job


CAPTURE_ROUTE = "/v1/jobs/capture"
CAPTURE_INPUT_STAGE = jobs.JOB_INPUT_STAGE


def _check_capture_options(options: dict, has_capture: bool) -> None:
    """guidance=capture goes with an upload (only), and the capture.* options parse as the stage will read them."""
    if "capture" in options and not has_capture:
        raise InvalidInput(f"options.capture: set by the server from an upload; send the file to {CAPTURE_ROUTE}",
                           field="options.capture")
    if options.get("guidance") != "capture" and not has_capture:
        return
    from pipeline.guidance.capture.guide import align_settings, capture_options, check_capture_choice

    try:
        check_capture_choice(options, has_capture)
    except InvalidInput as exc:
        hint = f" (upload it as the form field capture of POST {CAPTURE_ROUTE})" if not has_capture else ""
        raise InvalidInput(exc.message + hint, field="capture") from None
    try:
        align_settings(capture_options(options))
    except InvalidInput as exc:
        raise InvalidInput(f"options.{exc.message}", field=f"options.{exc.field}") from None


def _params(body: JobCreate, settings, has_capture: bool = False) -> JobParams:
    if len(body.prompt) > settings.max_prompt_chars:
        raise InvalidInput(
            f"prompt: expected at most {settings.max_prompt_chars} characters, got {len(body.prompt)}", field="prompt"
        )
    options = body.options.model_dump(exclude_none=True, by_alias=True)
    try:
        parse_drape_options(options)
    except InvalidInput as exc:  # its fields are the stage's ("pose", "body.height"): here they are options.*
        raise InvalidInput(f"options.{exc.message}", field=f"options.{exc.field}") from None
    _check_capture_options(options, has_capture)
    return JobParams(prompt=body.prompt, seed=body.seed or 0, preset=body.preset or DEFAULT_PRESET, options=options)


@router.post(
    "",
    status_code=202,
    response_model=JobPublic,
    responses=error_responses(409, 422, 503, *CALLER_ERRORS),
)
def submit_job(
    body: JobCreate,
    request: Request,
    response: Response,
    owner: OwnerDep,
    settings: SettingsDep,
    idempotency_key: Annotated[str | None, Header(max_length=200)] = None,
) -> Response:
    """Queue a garment job; a repeated ``Idempotency-Key`` returns the job it created."""
    params = _params(body, settings)
    return _accepted(_submit(params, body, request, response, owner, settings, idempotency_key), response)


def _accepted(public: JobPublic, response: Response) -> Response:
    """The 202 with the body ``response_model`` would send (and the ``Location`` the route set). Sent as is: FastAPI
    would check a returned model once more in a second thread-pool hop of a sync route (BENCHMARKS.md, Service)."""
    headers = {"Location": response.headers["location"]} if "location" in response.headers else None
    return Response(public.model_dump_json(by_alias=True), status_code=202, media_type="application/json",
                    headers=headers)


def _submit(params: JobParams, body: JobCreate, request: Request, response: Response, owner: str, settings,
            idempotency_key: str | None, store_inputs: Callable[[object, str], None] | None = None) -> JobPublic:
    """Create and queue the job; ``store_inputs(session, job_id)`` stores and records its input files (a capture)
    in the transaction that creates it, so a worker never sees the job without them."""
    callback_url = webhooks.check_callback(settings, owner, body.callback_url) if body.callback_url else None
    check_compute(params, settings)
    check_plugins(params, settings)
    url = settings.resolved_database_url()
    with session_scope(url) as session:
        if idempotency_key:
            existing = jobs.find_idempotent(session, owner, idempotency_key)
            if existing is not None:
                return _replay(request, session, existing, params, callback_url)
        if jobs.count_active(session, owner) >= settings.max_active_jobs_per_key:
            raise HTTPException(
                status_code=429,
                detail={"code": "too_many_active_jobs",
                        "message": f"this key already has {settings.max_active_jobs_per_key} queued or running "
                                   "jobs; wait for one to finish or cancel one"},
                headers=retry_after_header(ACTIVE_LIMIT_RETRY_S),
            )
        check_heavy(session, owner, params, settings)
        try:
            job, runs = jobs.new_job(session, owner=owner, params=params, idempotency_key=idempotency_key,
                                     callback_url=callback_url)
            if store_inputs is not None:
                store_inputs(session, job.id)
            first_stage = job.plan[0]
            session.commit()
        except IntegrityError:
            # the same key raced us: answer with the job that won
            session.rollback()
            existing = jobs.find_idempotent(session, owner, idempotency_key or "")
            if existing is None:
                raise
            return _replay(request, session, existing, params, callback_url)
        # enqueue only after the commit, so a worker never sees a job that is not in the database yet; the session
        # holds no transaction meanwhile, and the reply reads the queue as it is once the job is on it
        request.app.state.enqueue(job.id, first_stage)
        response.headers["Location"] = f"/v1/jobs/{job.id}"
        return _public(request, session, job, runs)


def _job_form(text: str) -> JobCreate:
    """The ``job`` form field: the JSON a ``POST /v1/jobs`` takes; its errors name ``job.<field>``."""
    try:
        return JobCreate.model_validate_json(text)
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(part) for part in first.get("loc", ())) or "job"
        message = str(first.get("msg", "invalid value")).removeprefix("Value error, ")
        raise InvalidInput(f"job.{where}: {message}", field=f"job.{where}") from None


@router.post(
    "/capture",
    status_code=202,
    response_model=JobPublic,
    responses=error_responses(409, 413, 422, 503, *CALLER_ERRORS),
)
def submit_capture_job(
    request: Request,
    response: Response,
    owner: OwnerDep,
    settings: SettingsDep,
    store: StoreDep,
    job: Annotated[str, Form(description='the job as JSON, as POST /v1/jobs takes it, with options.guidance '
                                         '"capture", e.g. {"prompt": "a pleated skirt", "options": {"guidance": '
                                         '"capture", "capture.up": "+z"}}')],
    capture: Annotated[UploadFile, File(description="the 3D Gaussian splat: a 3DGS .ply (SH degree 0-3) or a .spz, "
                                                    "at most GARMENTDREAMER_MAX_CAPTURE_BYTES")],
    idempotency_key: Annotated[str | None, Header(max_length=200)] = None,
) -> Response:
    """Queue a garment job guided by the user's own capture (multipart: ``job`` JSON + ``capture`` file).

    The file is checked before the job is made (a 3DGS PLY or .spz with Gaussians and a garment-sized object among
    them; 422 naming ``capture`` otherwise) and stored as the job's input ``input/capture.ply`` (or ``.spz``).
    """
    from pipeline.guidance.capture.guide import check_capture
    from pipeline.guidance.capture.io import CAPTURE_FILES
    from worker.store import artifact_key

    body = _job_form(job)
    body.options.capture = CAPTURE_FILES["ply"]
    params = _params(body, settings, has_capture=True)  # the options first: their errors name options.*
    with tempfile.TemporaryDirectory(prefix="capture-") as folder:
        path = Path(folder) / "upload"
        with path.open("wb") as handle:
            shutil.copyfileobj(capture.file, handle, length=1 << 20)
        # CPU here, once (about a second per 100k Gaussians): a bad scan is refused now, not minutes later
        summary = check_capture(path, dict(params.options))
        name = CAPTURE_FILES[summary["format"]]
        body.options.capture = name
        params = _params(body, settings, has_capture=True)

        def store_inputs(session, job_id: str) -> None:
            stored = store.put_file(artifact_key(job_id, CAPTURE_INPUT_STAGE, name), path)
            jobs.record_artifact(session, job_id, stage=CAPTURE_INPUT_STAGE, file=name,
                                 name=f"{CAPTURE_INPUT_STAGE}/{name}", key=stored.key, size_bytes=stored.size_bytes,
                                 sha256=stored.sha256, content_type="application/octet-stream", preview=False)

        return _accepted(_submit(params, body, request, response, owner, settings, idempotency_key, store_inputs),
                         response)


def _public(request: Request, session, job, runs: list | None = None) -> JobPublic:
    return job_public(session, job, store=request.app.state.store, settings=request.app.state.settings, runs=runs)


def _replay(request: Request, session, existing, params: JobParams, callback_url: str | None) -> JobPublic:
    if existing.request_sha256 != jobs.request_digest(params, callback_url):
        raise HTTPException(
            status_code=409,
            detail={"code": "idempotency_key_reused", "field": "Idempotency-Key",
                    "message": "Idempotency-Key: this key was used for a different request"},
        )
    return _public(request, session, existing)


@router.get("", response_model=JobPage, responses=error_responses(422, *CALLER_ERRORS))
def list_jobs(
    request: Request,
    session: SessionDep,
    owner: OwnerDep,
    state: JobState | None = None,
    limit: Annotated[int, Query(ge=1, le=100)] = 20,
    cursor: Annotated[str | None, Query(pattern=r"^[0-9]{1,18}$")] = None,
) -> JobPage:
    """The caller's jobs, newest first."""
    rows = jobs.list_jobs(session, owner, state=state, limit=limit + 1, cursor=int(cursor) if cursor else None)
    page = rows[:limit]
    next_cursor = str(page[-1].seq) if len(rows) > limit else None
    return JobPage(items=[_public(request, session, job) for job in page], next_cursor=next_cursor)


@router.get("/{job_id}", response_model=JobPublic, responses=error_responses(404, 422, *CALLER_ERRORS))
async def get_job(job_id: str, request: Request, owner: OwnerDep, settings: SettingsDep) -> Response:
    """One job: state, stage, progress, queue position, error, and once it has ended its outputs."""
    cache: JobBodyCache = request.app.state.job_cache
    # ``async``: a sync route is a thread-pool hop per read, which cost more than a cached read itself; the
    # version check runs on the event loop only where it is a local file read (``JobBodyCache.inline``)
    if cache.inline:
        cached = cache.lookup(job_id, owner)
    else:
        cached = await run_in_threadpool(cache.lookup, job_id, owner)
    if cached is not None:
        return Response(cached, media_type="application/json")
    body = await run_in_threadpool(_built_job_body, cache, job_id, request, owner, settings)
    return Response(body, media_type="application/json")


def _built_job_body(cache: JobBodyCache, job_id: str, request: Request, owner: str, settings) -> bytes:
    """The full path of a status read (ORM queries, the public model), kept in the cache when it may be reused."""
    version = cache.version(job_id)  # read before the body: a write in between leaves the body the newer one
    with session_scope(settings.resolved_database_url()) as session:
        public = _public(request, session, owned_job_or_404(session, job_id, owner))
    body = public.model_dump_json().encode()
    fresh_for_s = _cacheable_for_s(public, settings)
    if fresh_for_s > 0 and version is not None:
        cache.keep(job_id, owner, version.updated_at, body, fresh_for_s)
    return body


CACHE_FRESH_S = 3600.0
"""How long a cached body is reused at most while its job record stays the same (every read still checks it)."""


def _cacheable_for_s(public: JobPublic, settings) -> float:
    """Seconds the body may be served again while the record is unchanged; 0: build it on every read
    (``api.job_cache`` says why for each case)."""
    if public.waiting is not None or public.queue_position is not None:
        return 0.0
    if public.callback_url and public.state not in ("queued", "running"):
        return 0.0
    if any(o.expires_at is not None for o in public.outputs):
        return settings.s3_presign_expiry_s / 2
    return CACHE_FRESH_S


@router.delete("/{job_id}", status_code=204, response_class=Response,
               responses={204: {"description": "the job is deleted (or was already gone)"},
                          **error_responses(404, 422, *CALLER_ERRORS)})
def delete_job(job_id: str, session: SessionDep, owner: OwnerDep, settings: SettingsDep, store: StoreDep,
               background: BackgroundTasks) -> Response:
    """Delete a job's artifacts (a queued or running job is canceled first); the record stays, as ``deleted``."""
    owned_job_or_404(session, job_id, owner)
    session.close()  # the removal has its own transactions; this read must not hold the row
    retention.delete_job(settings, store, job_id)
    background.add_task(webhooks.deliver, settings, job_id)  # job.canceled, if it was running (after the answer)
    return Response(status_code=204)


@router.post("/{job_id}/cancel", response_model=JobPublic, responses=error_responses(404, 422, *CALLER_ERRORS))
def cancel_job(job_id: str, session: SessionDep, owner: OwnerDep, request: Request,
               background: BackgroundTasks) -> JobPublic:
    """Cancel a queued or running job (a running stage stops within seconds); an ended job is returned as is."""
    job = owned_job_or_404(session, job_id, owner)
    if jobs.cancel_job(session, job):
        session.commit()
        request.app.state.notify(job.id)
        background.add_task(webhooks.deliver, request.app.state.settings, job.id)  # after the answer is sent
    return _public(request, session, job)
