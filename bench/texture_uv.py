"""``python -m bench.texture_uv``: the texture stage on a sewn garment with its pattern's panels as UV charts,
against xatlas's charts of the same mesh (the baseline), in the same run on the same inputs.

The job runs once up to ``deform`` (``--prompt``, draft preset, sewn template; the export follows); the texture stage runs twice
on copies of that folder: once as it is (``template.panels.npz`` present: panel charts) and once without the
panels file (xatlas). Held-out PSNR is against Gaussian renders neither run trained on. Last line: one JSON object.
"""

from __future__ import annotations

import argparse
import json
import shutil
import tempfile
import time
from pathlib import Path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--prompt", default="a red and white striped pleated mini skirt")
    parser.add_argument("--preset", default="draft")
    parser.add_argument("--job", type=Path, help="a job folder that already ran to deform (skips the job run)")
    args = parser.parse_args()

    from pipeline.runner import run_pipeline
    from pipeline.stage import JobParams, StageContext
    from pipeline.texture.stage import run_texture

    work = Path(tempfile.mkdtemp(prefix="bench-texture-uv-"))
    job = args.job
    if job is None:
        job = work / "job"
        run_pipeline(JobParams(prompt=args.prompt, seed=0, preset=args.preset, options={"template": "pattern"}), job,
                until="deform")
    rows, figures = [], {}
    for layout in ("xatlas", "panels"):
        folder = work / layout
        shutil.copytree(job, folder)
        if layout == "xatlas":
            (folder / "template.panels.npz").unlink(missing_ok=True)
        spec = json.loads((folder / "spec.json").read_text())
        started = time.perf_counter()
        m = run_texture(StageContext(folder, JobParams(prompt=spec["prompt"], seed=0, preset=args.preset), "texture")).metrics
        seconds = time.perf_counter() - started
        figures[layout] = {k: m[k] for k in ("uv_layout", "charts", "uv_utilization", "texel_coverage",
                                             "held_out_psnr_db", "held_out_psnr_interior_db", "seam_ratio",
                                             "textured_vertices")}
        figures[layout]["stage_seconds"] = round(seconds, 1)
        f = figures[layout]
        rows.append(f"| {layout} | {f['charts']} | {f['uv_utilization']:.3f} | {f['held_out_psnr_db']:.2f} | "
                    f"{f['held_out_psnr_interior_db']:.2f} | {f['seam_ratio']:.2f} | {f['textured_vertices']} | {seconds:.0f} |")
    print("| UV layout | charts | atlas utilisation | held-out PSNR dB | interior PSNR dB | seam / interior jump | "
          "textured vertices | texture stage s |")
    print("|---|---|---|---|---|---|---|---|")
    for row in rows:
        print(row)
    shutil.rmtree(work, ignore_errors=True)
    print(json.dumps({"prompt": args.prompt, "preset": args.preset, **figures}, sort_keys=True))


if __name__ == "__main__":
    main()
