"""Gaussian stage figures: seconds (wall and CPU) per preset and per iteration, held-out PSNR / IoU per print.

``python -m bench.splats`` prints a table, then one JSON line. Workloads: real templates (the parse and template
stages run first, untimed) for prompts that span the prints: solid denim, white-on-red stripes, navy/white stripes
on a t-shirt, plaid, polka dots. Each case runs the splats stage through the runner, embedded guide, seed 0.

Baselines, measured in the same run:
- ``baseline``: the stage as of session 2 (commit 4ca08ad): 3DGS's classic 0.3 px^2 dilation without opacity
  compensation, 12k Gaussians grown to 20k, 64/128/256 px from 0/30/60%, colour/opacity lr 0.0125/0.05, training
  targets one sample per pixel; on every case in draft (``BENCH_SPLATS_BASELINE=0`` skips);
- one draft optimisation step with the renderer's pure-torch compositor instead of the numba tile kernel.

``BENCH_SPLATS_PRESETS`` (default ``draft,standard``) and ``BENCH_SPLATS_CASES`` (comma-separated case names)
narrow the run.
"""

from __future__ import annotations

import dataclasses
import json
import os
import tempfile
import time
from pathlib import Path

import pipeline.render  # noqa: F401  (sets the OpenMP wait policy before torch loads)

CASES = {
    "denim": "a solid red denim skirt",
    "white_on_red": "a red skirt with white stripes",
    "navy_tee": "a navy and white striped t-shirt",
    "plaid": "a red and green plaid skirt",
    "dots": "a black dress with white polka dots",
}
BASELINE_SPLATS = {"init_points": 12000, "max_gaussians": 20000, "resolution_schedule_px": (64, 128, 256),
                   "resolution_steps_at": (0.0, 0.3, 0.6), "lr_color": 0.0125, "lr_opacity": 0.05}
BASELINE_OPTIONS = {"guidance.train_supersample": 1}
BASELINE_RASTERIZE_MODE = "classic"


def _prepare(folder: Path, prompt: str, preset: str) -> None:
    from pipeline.registry import get_stage
    from pipeline.runner import run_one_stage
    from pipeline.stage import JobParams

    params = JobParams(prompt=prompt, seed=0, preset=preset)
    for name in ("parse", "template"):
        run_one_stage(get_stage(name), folder, params)


def _stage_run(case: str, prompt: str, preset: str, folder: Path, baseline: bool = False) -> dict:
    import functools

    import pipeline.splats.optimize as optimize
    import pipeline.splats.views as views
    import pipeline.stage as stage_module
    from pipeline.presets import get_preset
    from pipeline.render.gaussians import render_gaussians
    from pipeline.registry import get_stage
    from pipeline.runner import run_one_stage
    from pipeline.stage import JobParams

    original = stage_module.get_preset
    if baseline:
        def old_preset(name: str):
            p = original(name)
            return dataclasses.replace(p, splats=dataclasses.replace(p.splats, **BASELINE_SPLATS))
        stage_module.get_preset = old_preset
        classic = functools.partial(render_gaussians, rasterize_mode=BASELINE_RASTERIZE_MODE)
        optimize.render_gaussians, views.render_gaussians = classic, classic
    try:
        params = JobParams(prompt=prompt, seed=0, preset=preset, options=BASELINE_OPTIONS if baseline else {})
        load0 = os.getloadavg()[0]
        started, cpu0 = time.perf_counter(), time.process_time()
        result = run_one_stage(get_stage("splats"), folder, params)
        wall, cpu = time.perf_counter() - started, time.process_time() - cpu0
    finally:
        stage_module.get_preset = original
        optimize.render_gaussians, views.render_gaussians = render_gaussians, render_gaussians
    m = result.metrics
    assert get_preset(preset) is not None
    return {"case": case, "preset": preset, "variant": "baseline" if baseline else "now", "stage_s": round(wall, 2),
            "cpu_s": round(cpu, 2), "per_iter_s": m["seconds_per_iteration"],
            "per_iter_cpu_s": m.get("cpu_seconds_per_iteration"), "iterations": m["iterations"],
            "gaussians": m["gaussians_final"], "psnr_db": m["heldout_psnr_db"], "psnr_min_db": m["heldout_psnr_min_db"],
            "mask_iou": m["mask_iou"], "iou_min": m["mask_iou_min"], "load": round((load0 + os.getloadavg()[0]) / 2, 2)}


def _step_seconds(folder: Path, reference: bool, repeats: int = 3) -> float:
    """Median seconds of one draft-size optimisation step (render one view, guide loss, backward)."""
    import numpy as np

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


def _targets_seconds(folder: Path) -> tuple[float, float]:
    """Seconds to render the draft 256 px training targets one by one, then through ``prepare`` (threads)."""
    import numpy as np

    from pipeline.guidance.embedded.guide import EmbeddedGuidance
    from pipeline.presets import get_preset
    from pipeline.splats.optimize import Framing, training_cameras
    from pipeline.splats.stage import load_scene

    config = get_preset("draft").splats
    scene = load_scene(folder, 0)
    cams = training_cameras(config, Framing.of(np.asarray(scene.vertices_m), config.fov_deg), 0)[
        config.resolution_schedule_px[-1]]
    guide = EmbeddedGuidance(scene)
    started = time.perf_counter()
    for i in range(len(cams)):
        guide.render_targets(cams[[i]], guide.options.train_supersample)
    one_by_one = time.perf_counter() - started
    guide = EmbeddedGuidance(scene)
    started = time.perf_counter()
    guide.prepare(cams)
    return one_by_one, time.perf_counter() - started


def main() -> None:
    presets = [p for p in os.environ.get("BENCH_SPLATS_PRESETS", "draft,standard").split(",") if p]
    names = [c for c in os.environ.get("BENCH_SPLATS_CASES", ",".join(CASES)).split(",") if c]
    with_baseline = os.environ.get("BENCH_SPLATS_BASELINE", "1") != "0"
    with_step = os.environ.get("BENCH_SPLATS_STEP", "1") != "0"
    rows = []
    step_s = baseline_step_s = None
    targets_s = (0.0, 0.0)
    with tempfile.TemporaryDirectory() as tmp:
        for preset in presets:
            for case in names:
                folder = Path(tmp) / f"{case}_{preset}"
                folder.mkdir()
                _prepare(folder, CASES[case], preset)
                if with_step and step_s is None and preset == "draft":
                    step_s = _step_seconds(folder, reference=False)
                    baseline_step_s = _step_seconds(folder, reference=True, repeats=1)
                    targets_s = _targets_seconds(folder)
                rows.append(_stage_run(case, CASES[case], preset, folder))
                print(json.dumps(rows[-1]), flush=True)
                if with_baseline and preset == "draft":
                    rows.append(_stage_run(case, CASES[case], preset, folder, baseline=True))
                    print(json.dumps(rows[-1]), flush=True)
    head = f"{'case':<14}{'preset':<10}{'variant':<10}{'wall s':>8}{'CPU s':>8}{'s/iter':>8}{'CPU/it':>8}{'iters':>6}"
    head += f"{'gauss.':>8}"
    print(head + f"{'PSNR':>7}{'min':>7}{'IoU':>7}{'min':>7}{'load':>6}")
    for r in rows:
        print(f"{r['case']:<14}{r['preset']:<10}{r['variant']:<10}{r['stage_s']:>8.1f}{r['cpu_s']:>8.1f}"
              f"{r['per_iter_s']:>8.3f}{r['per_iter_cpu_s']:>8.3f}{r['iterations']:>6}{r['gaussians']:>8}{r['psnr_db']:>7.2f}"
              f"{r['psnr_min_db']:>7.2f}{r['mask_iou']:>7.3f}{r['iou_min']:>7.3f}{r['load']:>6.1f}")
    figures: dict = {}
    if step_s is not None:
        print(f"one draft step: numba {step_s:.3f} s, pure-torch reference {baseline_step_s:.3f} s "
              f"({baseline_step_s / step_s:.1f}x)")
        figures.update({"step_s": round(step_s, 4), "step_baseline_s": round(baseline_step_s, 4)})
        print(f"draft training targets (256 px pool): one by one {targets_s[0]:.2f} s, "
              f"prepare (threads) {targets_s[1]:.2f} s")
        figures.update({"targets_one_by_one_s": round(targets_s[0], 3), "targets_prepare_s": round(targets_s[1], 3)})
    for r in rows:
        key = f"{r['case']}_{r['preset']}" + ("_baseline" if r["variant"] == "baseline" else "")
        figures[key] = {k: r[k] for k in ("stage_s", "cpu_s", "per_iter_s", "per_iter_cpu_s", "psnr_db", "psnr_min_db",
                                          "mask_iou", "iou_min", "load")}
    for preset in presets:
        mine = [r for r in rows if r["preset"] == preset and r["variant"] == "now"]
        if mine:
            figures[f"{preset}_all_psnr_ge_28"] = all(r["psnr_db"] >= 28.0 for r in mine)
            figures[f"{preset}_all_iou_ge_0.97"] = all(r["mask_iou"] >= 0.97 for r in mine)
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
