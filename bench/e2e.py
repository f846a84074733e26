"""End-to-end figures: every stage of `garmentdreamer generate` per preset, with the quality the stages report.

``python -m bench.e2e [--presets draft,standard] [--prompts "a red denim skirt with pleats;..."]`` prints one row
per (prompt, preset) and, as its last line, one JSON object. Wall and CPU seconds per stage come from the runner;
the template stage's first run also builds and caches the reference body (80-150 s once per machine), so a
warm-up template run is made first and its time reported apart. Same-run baseline: the template stage alone
(no optimisation, a fixed amount of meshing work) is timed again after the runs, so a reader can see how much the
machine's load moved between them (absolute times drift up to 5x on these shared machines; ratios hold).
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path
from typing import Any

import pipeline  # noqa: F401  (sets the OpenMP wait policy before torch loads)

DEFAULT_PROMPTS = ("a red denim skirt with pleats", "a navy and white striped t-shirt")
STAGE_ORDER = ("parse", "template", "splats", "deform", "texture", "drape", "export")


def _run(prompt: str, preset: str, folder: Path, until: str | None = None) -> dict[str, Any]:
    from pipeline.runner import run_pipeline
    from pipeline.stage import JobParams

    load0 = os.getloadavg()[0]
    wall0, cpu0 = time.perf_counter(), time.process_time()
    metrics = run_pipeline(JobParams(prompt=prompt, seed=0, preset=preset), folder, until=until)
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    return {"metrics": metrics, "wall_s": round(wall, 1), "cpu_s": round(cpu, 1),
            "load": round((load0 + os.getloadavg()[0]) / 2, 1)}


def _row(prompt: str, preset: str, run: dict[str, Any]) -> dict[str, Any]:
    m = run["metrics"]
    seconds = m.get("seconds", {})
    texture = m.get("texture", {})
    splats = m.get("splats", {})
    return {
        "prompt": prompt, "preset": preset, "total_s": run["wall_s"], "cpu_s": run["cpu_s"], "load": run["load"],
        **{f"{name}_s": round(float(seconds.get(name, 0.0)), 1) for name in STAGE_ORDER},
        "splats_psnr_db": splats.get("heldout_psnr_db"), "splats_iou": splats.get("mask_iou"),
        "texture_psnr_db": texture.get("held_out_psnr_db"), "seam_ratio": texture.get("seam_ratio"),
        "gltf_errors": m.get("export", {}).get("gltf_errors"),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--presets", default="draft,standard")
    parser.add_argument("--prompts", default=";".join(DEFAULT_PROMPTS), help="prompts separated by ';'")
    args = parser.parse_args()
    presets = [p for p in args.presets.split(",") if p]
    prompts = [p.strip() for p in args.prompts.split(";") if p.strip()]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        _run(prompts[0], "draft", Path(tmp) / "warm", until="template")  # builds the body cache if missing
        before = _run(prompts[0], "draft", Path(tmp) / "before", until="template")
        baseline_before = before["metrics"]["seconds"]["template"]
        for preset in presets:
            for i, prompt in enumerate(prompts):
                rows.append(_row(prompt, preset, _run(prompt, preset, Path(tmp) / f"{preset}_{i}")))
                print(json.dumps(rows[-1]), flush=True)
        again = _run(prompts[0], "draft", Path(tmp) / "again", until="template")
        baseline_after = again["metrics"]["seconds"]["template"]
    head = f"{'prompt':<36}{'preset':<10}" + "".join(f"{s:>9}" for s in STAGE_ORDER[1:])
    print(head + f"{'total':>8}{'CPU s':>8}{'load':>6}{'G-PSNR':>8}{'T-PSNR':>8}{'seams':>7}")
    for r in rows:
        stages = "".join(f"{r[f'{s}_s']:>9.1f}" for s in STAGE_ORDER[1:])
        print(f"{r['prompt'][:35]:<36}{r['preset']:<10}{stages}{r['total_s']:>8.1f}{r['cpu_s']:>8.1f}{r['load']:>6.1f}"
              f"{r['splats_psnr_db'] or 0:>8.2f}{r['texture_psnr_db'] or 0:>8.2f}{r['seam_ratio'] or 0:>7.2f}")
    print(f"baseline: draft template stage {baseline_before:.2f} s before the runs, {baseline_after:.2f} s after")
    print(json.dumps({"runs": rows, "template_baseline_s": {"before": round(baseline_before, 2),
                                                             "after": round(baseline_after, 2)}}))


if __name__ == "__main__":
    main()
