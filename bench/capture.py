"""The capture route (guidance=capture): seconds per stage for a 100k-Gaussian capture, and the Chamfer distance of
what it makes to the known garment the capture was made from.

``python -m bench.capture [--gaussians 100000] [--preset draft] [--prompt "a red pleated skirt"] [--reuse DIR]``

The known garment is a knife-pleated skirt built on its own (pipeline.guidance.capture.synthetic), hanging from the
template's waist, 12 cm longer and flaring 7 cm past its hem; its capture has ``--gaussians`` Gaussians on the
garment (SH degree 3, 1.5 mm position noise) plus 3% floaters and a floor of 25% more, in a trainer's frame (a
random rotation, 2.7 units to the metre, an offset). The prompt's parse and template stages run first (or, with
``--reuse DIR``, their files and times are taken from an earlier run's folder: the template is minutes on CPU);
then splats (read, crop, align, render the 24 views), deform, texture and export run as a job would. Chamfer:
symmetric mean surface distance (20k samples a side) to the known garment, in mm and in % of the body's height;
the template's own distance is the same-run baseline (what the route would give without the capture's shape), and
the embedded guide's Gaussian stage on the same template, timed in the same run, is the baseline of the splats time
(what a prompt-only job spends there instead).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import tempfile
import time
from pathlib import Path
from typing import Any

import pipeline  # noqa: F401  (sets the OpenMP wait policy before torch loads)

STAGES_BEFORE = ("parse", "template")
STAGES_AFTER = ("splats", "deform", "texture", "export")


def _timed_stage(name: str, folder: Path, params) -> dict[str, float]:
    from pipeline.registry import get_stage
    from pipeline.runner import run_one_stage

    wall0, cpu0 = time.perf_counter(), time.process_time()
    run_one_stage(get_stage(name), folder, params)
    return {"wall_s": round(time.perf_counter() - wall0, 2), "cpu_s": round(time.process_time() - cpu0, 2)}


def _chamfer_mm(folder: Path, name: str, known) -> float:
    from pipeline.deform.metrics import surface_distance
    from pipeline.template.io import read_template_ply

    verts, faces = read_template_ply(folder / name)
    return 1000 * surface_distance(verts, faces, known.vertices_m, known.faces)["chamfer_m"]


def _points_chamfer_mm(points, known) -> float:
    import numpy as np
    import trimesh
    from scipy.spatial import cKDTree

    samples, _ = trimesh.sample.sample_surface(trimesh.Trimesh(known.vertices_m, known.faces, process=False),
                                               20000, seed=1)
    pick = np.random.default_rng(0).choice(len(points), min(20000, len(points)), replace=False)
    d1, _ = cKDTree(samples).query(points[pick])
    d2, _ = cKDTree(points).query(samples)
    return 1000 * 0.5 * float(d1.mean() + d2.mean())


def run(gaussians: int, preset: str, prompt: str, reuse: Path | None, folder: Path) -> dict[str, Any]:
    import numpy as np

    from pipeline.body import load_body
    from pipeline.geometry import boundary_loops
    from pipeline.guidance.capture.io import read_capture
    from pipeline.guidance.capture.synthetic import CaptureRecipe, pleated_skirt, synthetic_capture
    from pipeline.render.splat_ply import write_splat_ply
    from pipeline.splats.stage import read_openings
    from pipeline.stage import JobParams
    from pipeline.template.io import read_template_ply

    seconds: dict[str, dict[str, float]] = {}
    plain = JobParams(prompt=prompt, seed=0, preset=preset)
    if reuse is not None:
        for name in ("spec.json", "template.ply", "template.openings.json", "metrics.json"):
            shutil.copy(reuse / name, folder / name)
        earlier = json.loads((reuse / "metrics.json").read_text())["seconds"]
        seconds.update({name: {"wall_s": round(earlier[name], 2), "reused": True} for name in STAGES_BEFORE})
    else:
        for name in STAGES_BEFORE:
            seconds[name] = _timed_stage(name, folder, plain)
    verts, faces = read_template_ply(folder / "template.ply")
    openings = read_openings(folder / "template.openings.json")
    known = pleated_skirt(verts, openings["waist"], openings["hem"], extra_length_m=0.12, flare_m=0.07)
    cloud, info = synthetic_capture(known, CaptureRecipe(gaussians=gaussians))
    write_splat_ply(folder / "capture.ply", cloud)
    params = JobParams(prompt=prompt, seed=0, preset=preset,
                       options={"guidance": "capture", "capture": "capture.ply"})
    for name in STAGES_AFTER:
        seconds[name] = _timed_stage(name, folder, params)
    baseline = folder / "embedded-baseline"
    baseline.mkdir(exist_ok=True)
    for name in ("spec.json", "template.ply", "template.openings.json"):
        shutil.copy(folder / name, baseline / name)
    seconds["splats (embedded guide, baseline)"] = _timed_stage("splats", baseline, plain)
    metrics = json.loads((folder / "metrics.json").read_text())
    guide = metrics["splats"]["guidance"]
    height_m = load_body().measurements.height_m
    aligned = read_capture(folder / "gaussians.ply").means.double().numpy()
    chamfer = {"template": _chamfer_mm(folder, "template.ply", known),
               "aligned_capture": _points_chamfer_mm(aligned, known),
               "coarse": _chamfer_mm(folder, "coarse.ply", known), "fine": _chamfer_mm(folder, "fine.ply", known)}
    true_up = info["rotation"] @ np.array([0.0, 1.0, 0.0])
    _, fine_faces = read_template_ply(folder / "fine.ply")
    fine_openings = read_openings(folder / "fine.openings.json")
    return {
        "prompt": prompt, "preset": preset, "gaussians_on_garment": gaussians, "gaussians_in_file": len(cloud),
        "gaussians_kept": guide["gaussians_kept"], "floaters_and_floor": info["floaters"] + info["floor"],
        "seconds": seconds, "splats_parts_s": guide["seconds"],
        "splats_render_s": metrics["splats"]["render_seconds"],
        "body_height_m": round(height_m, 4),
        "chamfer_mm": {k: round(v, 2) for k, v in chamfer.items()},
        "chamfer_pct_height": {k: round(v / (10 * height_m), 3) for k, v in chamfer.items()},
        "scale_error_pct": round(100 * (guide["alignment"]["scale"] * info["units_per_m"] - 1), 3),
        "up_error_deg": round(float(np.degrees(np.arccos(np.clip(true_up @ np.asarray(
            guide["alignment"]["up_in_capture"]), -1, 1)))), 3),
        "openings_fine": sorted(fine_openings), "boundary_loops_fine": len(boundary_loops(fine_faces)),
        "texture_heldout_psnr_db": metrics.get("texture", {}).get("held_out_psnr_db"),
        "load": round(os.getloadavg()[0], 1), "cpus": os.cpu_count(),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--gaussians", type=int, default=100_000)
    parser.add_argument("--preset", default="draft")
    parser.add_argument("--prompt", default="a red pleated skirt")
    parser.add_argument("--reuse", type=Path, default=None, help="take spec and template from this run folder")
    parser.add_argument("--keep", type=Path, default=None, help="write the run's files here (default: a temp dir)")
    args = parser.parse_args()
    folder = args.keep or Path(tempfile.mkdtemp(prefix="bench-capture-"))
    folder.mkdir(parents=True, exist_ok=True)
    try:
        row = run(args.gaussians, args.preset, args.prompt, args.reuse, folder)
    finally:
        if args.keep is None:
            shutil.rmtree(folder, ignore_errors=True)
    print(f"capture route, {row['preset']}, {row['gaussians_in_file']} Gaussians in the file "
          f"({row['gaussians_on_garment']} on the garment), {row['cpus']} CPUs, load {row['load']}")
    print("| stage | wall s | CPU s |")
    print("|---|---|---|")
    for name, s in row["seconds"].items():
        print(f"| {name} | {s['wall_s']} | {s.get('cpu_s', '(reused)')} |")
    print(f"splats parts (s): {row['splats_parts_s']}, render {row['splats_render_s']}")
    print("| mesh | Chamfer to the known garment (mm) | % body height |")
    print("|---|---|---|")
    for name, mm in row["chamfer_mm"].items():
        print(f"| {name} | {mm} | {row['chamfer_pct_height'][name]} |")
    print(f"alignment: scale error {row['scale_error_pct']}%, up error {row['up_error_deg']} deg; fine openings "
          f"{row['openings_fine']}, {row['boundary_loops_fine']} boundary loops")
    print(json.dumps(row))


if __name__ == "__main__":
    main()
