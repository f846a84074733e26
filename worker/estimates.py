"""How long stages take: recorded stage times per preset, a measured table for when nothing is recorded yet, and
the compute estimate of a whole job that the API checks at submit.

Figures are wall seconds on the reference machine (2 CPU cores, embedded guidance; BENCHMARKS.md). The waiting
estimate prefers what this deployment recorded (``stage_runs.seconds``, the same figures ``/metrics`` sums), so a
faster or slower machine corrects it after a few jobs; the submit check uses the table only, so a refusal does not
depend on what ran before.
"""

from __future__ import annotations

import time
from collections import defaultdict
from dataclasses import dataclass
from typing import Any

from sqlalchemy import select
from sqlalchemy.orm import Session

from pipeline.presets import PRESETS, Preset
from pipeline.registry import plan
from worker.db import Job, StageRun

# Draft and standard: bench.e2e per stage (BENCHMARKS.md, End to end); high: not measured end to end, scaled from
# standard by the vertex and iteration budgets (about 3x), rounded up. The template is sewn from its pattern by the
# cloth engine (BENCHMARKS.md, Sewn templates: draft 12-45 s a garment, standard 120-265 s on a loaded machine); the
# distance-field template it replaced took 1-6 s, the figure this table held until session 11.
DEFAULT_STAGE_S: dict[str, dict[str, float]] = {
    "draft": {"parse": 0.2, "template": 20.0, "splats": 15.0, "deform": 23.0, "texture": 18.0, "drape": 30.0,
              "export": 1.0},
    "standard": {"parse": 0.2, "template": 120.0, "splats": 30.0, "deform": 45.0, "texture": 35.0, "drape": 60.0,
                 "export": 2.5},
    "high": {"parse": 0.2, "template": 360.0, "splats": 120.0, "deform": 180.0, "texture": 150.0, "drape": 120.0,
             "export": 7.0},
}
"""The drape entry is its fixed part (placing, settling, exports); its frames are counted on top."""
DRAPE_FRAME_S_PER_1K_VERTICES = 0.4
"""One simulated frame per thousand garment vertices (BENCHMARKS.md, Drape, 2 cores, load ~2): 0.21 s at 5k
(1.04 s a frame), 0.37 s at 20k (7.5 s); the larger figure, since standard's textured mesh is about twice its
template budget and the cost grows a little faster than the vertices."""
DRAPE_DEFAULT_FPS = 24.0
"""``pipeline.drape.drape.DrapeConfig.fps`` (not imported: that module loads the cloth engine)."""
RECORDED_PER_KEY = 20
"""Mean of the newest this many finished runs of one (stage, preset)."""
RECORDED_ROWS = 2000
CACHE_S = 5.0


def default_stage_s(stage: str, preset: str) -> float:
    table = DEFAULT_STAGE_S.get(preset, DEFAULT_STAGE_S["high"])
    return table.get(stage, max(table.values()))


_cache: dict[int, tuple[float, dict[tuple[str, str], float]]] = {}


def forget_recorded() -> None:
    """Drop the cached recorded times (the next read goes to the database)."""
    _cache.clear()


def recorded_stage_s(session: Session) -> dict[tuple[str, str], float]:
    """(stage, preset) -> mean seconds of its newest finished runs; re-read at most every few seconds per engine."""
    engine_id = id(session.get_bind())
    cached = _cache.get(engine_id)
    now = time.monotonic()
    if cached is not None and now - cached[0] < CACHE_S:
        return cached[1]
    rows = session.execute(
        select(StageRun.stage, StageRun.seconds, Job.params)
        .join(Job, Job.id == StageRun.job_id)
        .where(StageRun.state == "succeeded", StageRun.seconds.is_not(None))
        .order_by(StageRun.id.desc())
        .limit(RECORDED_ROWS)
    ).all()
    samples: dict[tuple[str, str], list[float]] = defaultdict(list)
    for stage, seconds, params in rows:
        bucket = samples[(stage, str((params or {}).get("preset", "draft")))]
        if len(bucket) < RECORDED_PER_KEY:
            bucket.append(float(seconds))
    means = {key: sum(values) / len(values) for key, values in samples.items()}
    _cache[engine_id] = (now, means)
    return means


def stage_estimate_s(recorded: dict[tuple[str, str], float], stage: str, preset: str) -> float:
    """What this deployment recorded for the stage at this preset, else the reference table."""
    return recorded.get((stage, preset), default_stage_s(stage, preset))


@dataclass(frozen=True)
class JobCompute:
    """Estimated compute of one job, and which option (a request field) costs most of it."""

    seconds: float
    field: str
    parts: dict[str, float]


def drape_frames(options: dict[str, Any]) -> int:
    from pipeline.drape.motion import DEFAULT_SECONDS

    motion = str(options.get("motion") or ("pose" if options.get("pose") else "walk"))
    seconds = float(options.get("seconds") or DEFAULT_SECONDS.get(motion, 2.0))
    fps = float(options.get("fps") or DRAPE_DEFAULT_FPS)
    return int(round(seconds * fps)) + 1


def draped_vertices(preset: Preset, deforms: bool) -> int:
    """The most vertices the drape's garment has: the template's budget, or, when the deformer runs, its remeshed
    mesh (edges ``remesh_edge_factor`` as long: 1 / factor^2 the vertices, up to its cap), which the drape gets
    whenever the deformer hands on its coarse or fine mesh (a job's draft trousers: 8.8k vertices, not the
    template's 3k: 3.5 s a frame, BENCHMARKS.md Drape). An upper bound: the submit check must not let through a job
    whose drape it underestimates."""
    budget = preset.template.vertex_budget
    if not deforms:
        return budget
    remeshed = int(budget / preset.deform.remesh_edge_factor ** 2)
    return max(budget, min(remeshed, preset.deform.remesh_max_vertices))


def job_compute(preset: str, options: dict[str, Any]) -> JobCompute:
    """The job's stages from the table plus, with drape, frames (seconds x fps) x the draped garment's vertices."""
    stages = [s.name for s in plan(options.get("until"), options, preset if preset in PRESETS else None)]
    base = sum(default_stage_s(stage, preset) for stage in stages if stage != "drape")
    parts = {"preset": base}
    if "drape" in stages:
        vertices = draped_vertices(PRESETS[preset] if preset in PRESETS else PRESETS["high"], "deform" in stages)
        frame_s = DRAPE_FRAME_S_PER_1K_VERTICES * vertices / 1000.0
        parts["options.seconds"] = default_stage_s("drape", preset) + drape_frames(options) * frame_s
    field = max(parts, key=parts.get)
    return JobCompute(seconds=sum(parts.values()), field=field, parts=parts)
