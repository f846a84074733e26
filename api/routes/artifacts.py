"""``/v1/jobs/{id}/artifacts``: what a job stored, with sizes and checksums; downloads stream or redirect."""

from __future__ import annotations

from fastapi import APIRouter, HTTPException
from fastapi.responses import RedirectResponse, StreamingResponse

from api.deps import OwnerDep, SessionDep, StoreDep
from api.presenters import artifact_public
from api.routes.jobs import owned_job_or_404
from api.openapi import CALLER_ERRORS, DOWNLOAD_RESPONSE, error_responses
from api.schemas import ArtifactList
from pipeline.errors import InvalidInput
from worker import jobs
from worker.db import GONE_STATES, Job
from worker.store import check_part

router = APIRouter(prefix="/v1/jobs", tags=["artifacts"])


def _checked_name(name: str) -> str:
    """``<stage>/<file>`` or ``<file>``, each part a plain name: nothing can point outside the job's prefix."""
    parts = name.split("/")
    if len(parts) > 2:
        raise InvalidInput(f"name: expected '<stage>/<file>' or '<file>', got {name!r}", field="name")
    for part in parts:
        check_part(part, "name")
    return name


def present_job_or_410(session, job_id: str, owner: str) -> Job:
    """The caller's job, if its artifacts are still there: a deleted or expired job answers 410 naming it."""
    job = owned_job_or_404(session, job_id, owner)
    if job.state in GONE_STATES:
        how = "was deleted" if job.state == "deleted" else "has expired (GARMENTDREAMER_JOB_RETENTION_S)"
        raise HTTPException(status_code=410, detail={
            "code": f"job_{job.state}", "message": f"job {job.id} {how}; its artifacts are gone"})
    return job


@router.get("/{job_id}/artifacts", response_model=ArtifactList,
            responses=error_responses(404, 410, 422, *CALLER_ERRORS))
def list_artifacts(job_id: str, session: SessionDep, owner: OwnerDep) -> ArtifactList:
    """Every file the job stored so far (previews included), with size and sha256."""
    present_job_or_410(session, job_id, owner)
    return ArtifactList(items=[artifact_public(job_id, a) for a in jobs.artifacts_of(session, job_id)])


@router.get(
    "/{job_id}/artifacts/{name:path}",
    response_class=StreamingResponse,
    responses={**DOWNLOAD_RESPONSE, **error_responses(404, 410, 422, *CALLER_ERRORS)},
)
def get_artifact(job_id: str, name: str, session: SessionDep, owner: OwnerDep, store: StoreDep):
    """One artifact: ``<stage>/<file>``, or a bare ``<file>`` for the newest of that name (e.g. ``garment.glb``)."""
    present_job_or_410(session, job_id, owner)
    artifact = jobs.find_artifact(session, job_id, _checked_name(name))
    if artifact is None:
        raise HTTPException(status_code=404, detail={"code": "not_found", "message": f"no artifact {name!r}"})
    url = store.presigned_url(artifact.key)
    if url is not None:
        return RedirectResponse(url, status_code=307)
    if store.size(artifact.key) != artifact.size_bytes:
        # The header would promise bytes the object does not have (the stream breaks mid-way): say so instead.
        raise HTTPException(status_code=500, detail={
            "code": "artifact_mismatch",
            "message": f"the stored object of {artifact.name!r} no longer matches its record; nothing was sent"})
    return StreamingResponse(
        store.iter_bytes(artifact.key),
        media_type=artifact.content_type,
        headers={
            "Content-Length": str(artifact.size_bytes),
            "ETag": f'"{artifact.sha256}"',
            "Content-Disposition": f'attachment; filename="{artifact.file}"',
        },
    )
