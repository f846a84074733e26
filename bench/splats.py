"""Gaussian stage figures: seconds per preset and per iteration, held-out PSNR / IoU, against a same-run baseline.

``python -m bench.splats`` prints a table, then one JSON line. The workload is the splats stage on a 0.45 m cone
skirt (red and maroon striped cotton, waistband). Baseline, measured in the same run: one optimisation step with the
renderer's pure-torch reference compositor (``render_gaussians_reference``) instead of the numba tile kernel.
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
import time
from pathlib import Path

import pipeline.render  # noqa: F401  (sets the OpenMP wait policy before torch loads)


def _stage_run(preset: str, folder: Path) -> dict:
    from pipeline.registry import get_stage
    from pipeline.runner import run_one_stage
    from pipeline.stage import JobParams

    started = time.perf_counter()
    result = run_one_stage(get_stage("splats"), folder, JobParams(prompt="a red striped skirt", seed=0, preset=preset))
    wall = time.perf_counter() - started
    m = result.metrics
    return {"preset": preset, "stage_s": round(wall, 2), "per_iter_s": m["seconds_per_iteration"],
            "iterations": m["iterations"], "gaussians": m["gaussians_final"], "psnr_db": m["heldout_psnr_db"],
            "mask_iou": m["mask_iou"]}


def _step_seconds(folder: Path, reference: bool, repeats: int = 3) -> float:
    """Median seconds of one draft-size optimisation step (render 192 px, guide loss, backward)."""
    import numpy as np
    import torch

    from pipeline.guidance.base import RenderedViews
    from pipeline.guidance.embedded.guide import EmbeddedGuidance
    from pipeline.presets import get_preset
    from pipeline.render.cameras import paper_views
    from pipeline.render.gaussians import render_gaussians, render_gaussians_reference
    from pipeline.splats.optimize import Framing
    from pipeline.splats.stage import initial_gaussians, load_scene

    config = get_preset("draft").splats
    scene = load_scene(folder, 0)
    guide = EmbeddedGuidance(scene)
    gaussians = initial_gaussians(scene, guide, config, 0)
    for t in gaussians.tensors().values():
        t.requires_grad_(True)
    framing = Framing.of(np.asarray(scene.vertices_m), config.fov_deg)
    cams = paper_views(framing.distance_m, config.fov_deg, config.resolution_schedule_px[-1], target=framing.center_m)[[8]]
    guide.render_targets(cams, guide.options.train_supersample)
    fn = render_gaussians_reference if reference else render_gaussians
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        out = fn(gaussians.means, gaussians.quats, gaussians.scales, gaussians.opacities, gaussians.colors, cams,
                 guide.background_rgb)
        guide.loss(RenderedViews(cams, out["rgb"], out["alpha"], out["normal"]), 0.5).total.backward()
        times.append(time.perf_counter() - started)
        for t in gaussians.tensors().values():
            t.grad = None
    return float(np.median(times))


def main() -> None:
    import importlib.util

    # The workload is the tests' cone skirt, written as template files by the splats tests' helper.
    helper = Path(__file__).resolve().parents[1] / "tests" / "splats" / "conftest.py"
    spec = importlib.util.spec_from_file_location("splats_test_fixtures", helper)
    fixtures = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(fixtures)
    write_template_folder = fixtures.write_template_folder

    presets = [p for p in os.environ.get("BENCH_SPLATS_PRESETS", "draft,standard").split(",") if p]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        look = {"pattern": "stripes", "material": "cotton", "details": ("waistband",),
                "colors": [("red", (0.8, 0.1, 0.12)), ("maroon", (0.5, 0.0, 0.05))]}
        base = write_template_folder(Path(tmp) / "base", **look)
        step_s = _step_seconds(base, reference=False)
        baseline_step_s = _step_seconds(base, reference=True)
        for preset in presets:
            folder = write_template_folder(Path(tmp) / preset, **look)
            rows.append(_stage_run(preset, folder))
    print(f"{'preset':<10}{'stage s':>9}{'s/iter':>9}{'iters':>7}{'gauss.':>8}{'PSNR dB':>9}{'IoU':>8}")
    for r in rows:
        print(f"{r['preset']:<10}{r['stage_s']:>9.2f}{r['per_iter_s']:>9.3f}{r['iterations']:>7}{r['gaussians']:>8}"
              f"{r['psnr_db']:>9.2f}{r['mask_iou']:>8.4f}")
    print(f"one draft step at 192 px: numba {step_s:.3f} s, pure-torch reference {baseline_step_s:.3f} s "
          f"({baseline_step_s / step_s:.1f}x)")
    figures = {"step_s": round(step_s, 4), "step_baseline_s": round(baseline_step_s, 4)}
    for r in rows:
        figures.update({f"{r['preset']}_stage_s": r["stage_s"], f"{r['preset']}_per_iter_s": r["per_iter_s"],
                        f"{r['preset']}_psnr_db": r["psnr_db"], f"{r['preset']}_mask_iou": r["mask_iou"]})
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
