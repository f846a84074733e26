"""Run stages in one working folder: the command line runs a whole plan, a worker runs one stage at a time."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

from pipeline.errors import MissingArtifact
from pipeline.registry import plan
from pipeline.stage import EventFn, JobParams, Stage, StageContext, StageResult, timed_run

METRICS_FILE = "metrics.json"


def _check_inputs(stage: Stage, workdir: Path) -> None:
    missing = [name for name in stage.inputs if not (workdir / name).is_file()]
    if missing:
        raise MissingArtifact(f"stage {stage.name!r} needs {', '.join(missing)}, which no earlier stage wrote")


def merge_metrics(workdir: Path, stage_name: str, metrics: dict[str, Any], seconds: float) -> None:
    """Fold one stage's metrics and wall time into metrics.json (``<stage>: {...}``, ``seconds: {stage: s}``)."""
    path = workdir / METRICS_FILE
    merged: dict[str, Any] = json.loads(path.read_text()) if path.is_file() else {}
    merged[stage_name] = metrics
    merged.setdefault("seconds", {})[stage_name] = round(seconds, 4)
    path.write_text(json.dumps(merged, indent=2, sort_keys=True) + "\n")


def run_one_stage(
    stage: Stage,
    workdir: Path,
    params: JobParams,
    on_event: EventFn | None = None,
    is_canceled: Callable[[], bool] | None = None,
) -> StageResult:
    """Run ``stage`` in ``workdir`` (inputs already there); returns its files, metrics.json included."""
    _check_inputs(stage, workdir)
    ctx = StageContext(workdir=workdir, params=params, stage_name=stage.name, on_event=on_event)
    if is_canceled is not None:
        ctx.is_canceled = is_canceled
    ctx.check_canceled()
    if on_event is not None:
        on_event({"type": "stage_started", "stage": stage.name})
    result, seconds = timed_run(stage, ctx)
    merge_metrics(workdir, stage.name, dict(result.metrics), seconds)
    files = tuple(dict.fromkeys((*result.files, METRICS_FILE)))
    if on_event is not None:
        on_event({"type": "stage_finished", "stage": stage.name, "seconds": round(seconds, 4), "files": list(files)})
    return StageResult(files=files, metrics=result.metrics)


def run_pipeline(
    params: JobParams,
    workdir: Path,
    until: str | None = None,
    on_event: EventFn | None = None,
) -> dict[str, Any]:
    """Run every planned stage in ``workdir``; returns the final metrics.json content."""
    workdir.mkdir(parents=True, exist_ok=True)
    for stage in plan(until, params.options, params.preset):
        run_one_stage(stage, workdir, params, on_event)
    return json.loads((workdir / METRICS_FILE).read_text())
