"""``python -m bench.fine_trace JOB_DIR [JOB_DIR ...]``: the fine stage's held-out error and its Chamfer to the
teacher every ``--every`` steps, run to the preset's last step (no early stop), on job folders that hold a template
and views.npz (``garmentdreamer generate PROMPT --until splats --out JOB_DIR``).

What the early stop (pipeline.deform.early_stop) is judged by: whether the held-out views it stops on rank the
fine stage's states as the teacher's surface, which the stage never sees, does. The job folders' deform files are
written over. Prints one row per check and, as its last line, one JSON object.
"""

from __future__ import annotations

import pipeline.render  # noqa: F401  (sets passive OpenMP waiting before torch loads)

import argparse
import json
from dataclasses import replace
from pathlib import Path

import numpy as np

import pipeline.deform.stage as deform_stage
from pipeline.deform.early_stop import HeldOutCheckpoints
from pipeline.stage import JobParams, StageContext


def trace_job(folder: Path, preset: str, every: int) -> list[dict]:
    """Each check's held-out figures with the teacher's Chamfer (mm) and normal angle (deg) of the same state."""
    from pipeline.guidance.scoring import job_truth, mesh_scores

    spec = json.loads((folder / "spec.json").read_text())
    ctx = StageContext(folder, JobParams(prompt=spec.get("prompt", ""), seed=0, preset=preset), "deform")
    truth = job_truth(folder, 0, {}, ctx.preset)
    if truth is None:
        raise SystemExit(f"{folder}: the job's guidance has no teacher to score against")

    class Scored(HeldOutCheckpoints):
        def observe(self, step: int, verts_unit: np.ndarray) -> bool:
            super().observe(step, verts_unit)
            scores = mesh_scores(self.frame.to_world(self.as_output(verts_unit)), self.faces, truth)
            self.log[-1].update(chamfer_mm=scores["chamfer_mm"], normal_angle_deg=scores["normal_angle_deg"])
            return False  # run every step

    base = deform_stage.deform_config
    deform_stage.deform_config = lambda c: replace(base(c), fine_check_every=every)
    deform_stage.HeldOutCheckpoints = Scored
    try:
        metrics = deform_stage.run_deform(ctx).metrics
    finally:
        deform_stage.deform_config, deform_stage.HeldOutCheckpoints = base, HeldOutCheckpoints
    start = metrics["fine_steps"]["reference"]
    return [{"step": 0, "error": start["error"], "note": "what the fine mesh would replace"},
            *metrics["fine_steps"]["checks"]]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folders", nargs="+", type=Path)
    parser.add_argument("--preset", default="draft")
    parser.add_argument("--every", type=int, default=25, help="steps between checks")
    args = parser.parse_args()
    out = {}
    print(f"{'job':<24} {'step':>5} {'held-out error':>15} {'Chamfer mm':>11} {'normal deg':>11} {'crossing':>9}")
    for folder in args.folders:
        rows = trace_job(folder, args.preset, args.every)
        for r in rows:
            print(f"{folder.name:<24} {r['step']:>5} {r['error']:>15.3f} {r.get('chamfer_mm', float('nan')):>11.3f} "
                  f"{r.get('normal_angle_deg', float('nan')):>11.2f} {r.get('self_intersections', ''):>9}")
        out[folder.name] = rows
    print(json.dumps(out))


if __name__ == "__main__":
    main()
