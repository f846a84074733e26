"""Submit-time limits that protect the workers: a job's estimated compute (422) and each key's heavy work (429).

Both answers name the request field to change: ``preset``, ``options.drape`` or ``options.seconds``.
"""

from __future__ import annotations

from fastapi import HTTPException
from sqlalchemy import select
from sqlalchemy.orm import Session

from api.ratelimit import retry_after_header
from pipeline.registry import plan
from pipeline.stage import JobParams
from worker import estimates, plugins, schedule, sweep
from worker.db import ACTIVE_STATES, Job
from worker.settings import Settings

HEAVY_RETRY_S = 60


def check_compute(params: JobParams, settings: Settings) -> None:
    """Refuse (422) a job whose estimated compute exceeds ``max_job_compute_s``; the field is what costs most."""
    compute = estimates.job_compute(params.preset, params.options)
    if compute.seconds <= settings.max_job_compute_s:
        return
    if compute.field == "options.seconds":
        frames = estimates.drape_frames(params.options)
        cause = (f"draping {frames} frames (options.seconds x options.fps) of a {params.preset} garment is about "
                 f"{compute.parts['options.seconds']:.0f} s")
        hint = "draw a shorter motion or fewer frames per second, or a lighter preset"
    else:
        cause = f"the {params.preset} preset's stages are about {compute.parts['preset']:.0f} s"
        hint = "use a lighter preset or stop earlier with options.until"
    raise HTTPException(status_code=422, detail={
        "code": "job_too_large", "field": compute.field,
        "message": f"{compute.field}: this job is estimated at {compute.seconds:.0f} s of compute ({cause}); this "
                   f"deployment allows at most {settings.max_job_compute_s:.0f} s per job: {hint}",
    })


def check_heavy(session: Session, owner: str, params: JobParams, settings: Settings) -> None:
    """Refuse (429) a ``high`` or drape job while the key already has ``max_heavy_jobs_per_key`` of them."""
    stages = [s.name for s in plan(params.options.get("until"), params.options, params.preset)]
    if not schedule.is_heavy(params.preset, stages):
        return
    active = session.execute(select(Job.preset, Job.drapes).where(Job.owner == owner, Job.state.in_(ACTIVE_STATES)))
    heavy = sum(1 for preset, drapes in active if schedule.drapes_or_high(preset, drapes))
    if heavy < settings.max_heavy_jobs_per_key:
        return
    # what makes it heavy: the high preset itself, else its drape (asked for, or the preset's default)
    field = "preset" if schedule.is_heavy(params.preset, []) else "options.drape"
    raise HTTPException(
        status_code=429,
        detail={"code": "too_many_heavy_jobs", "field": field,
                "message": f"{field}: this key already has {heavy} queued or running high or drape jobs (at most "
                           f"{settings.max_heavy_jobs_per_key}); wait for one to finish, or submit without "
                           f"{'drape' if field == 'options.drape' else 'the high preset'}"},
        headers=retry_after_header(HEAVY_RETRY_S),
    )


def check_plugins(params: JobParams, settings: Settings) -> None:
    """Refuse (422) a guidance or normals plug-in that no live worker of this deployment can run (its model
    folder, or the diffusion extra, is missing there): the job would only fail minutes later in its stage."""
    asked = plugins.requested(params.options)
    if all(plugin in plugins.EMBEDDED for _, plugin in asked):
        return  # every worker runs these (no weights): no need to read the workers' beats (a query per submit)
    offered = sweep.offered_plugins(settings)
    for field, plugin in asked:
        if plugin in offered:
            continue
        kind, name = plugin.split(":")
        folder = plugins.MODEL_PLUGINS.get(plugin)
        need = f"its model folder ({folder}) and the diffusion extra" if folder else "it"
        raise HTTPException(status_code=422, detail={
            "code": "plugin_unavailable", "field": field,
            "message": f"{field}: this deployment cannot run {kind} {name!r}: no live worker has {need}; "
                       f"expected one of {', '.join(sorted(p.split(':')[1] for p in offered if p.startswith(kind)))}",
        })
