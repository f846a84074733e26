"""``python -m bench.capture_align``: how well a capture's similarity is found, per known garment and anchor.

Known garments (``pipeline.guidance.capture.synthetic``, not templates): the draft sewn t-shirt made looser by each
``--eases-mm`` (``loose_top``: nothing at the shoulder line, all of it 7 cm below, folds, a finer mesh) and a
knife-pleated skirt 12 cm longer than its template (on the sewn knee skirt). Each is captured (15,000 Gaussians,
floaters, a floor, a trainer's frame), cropped as the stage crops it, and aligned onto its template with
``anchor=whole``, ``anchor=top`` (the default), and ``anchor=top`` with the true scale given. Figures: the scale
error, and the Chamfer (mm) of the aligned Gaussians to the known garment (20k samples); the baseline, same run, is
the template's own Chamfer to the known garment. Last line: one JSON object.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import trimesh
from scipy.spatial import cKDTree

REPO = Path(__file__).resolve().parents[1]


def _chamfer_mm(points: np.ndarray, known) -> float:
    samples, _ = trimesh.sample.sample_surface(trimesh.Trimesh(known.vertices_m, known.faces, process=False), 20000,
                                               seed=1)
    d1, _ = cKDTree(samples).query(points)
    d2, _ = cKDTree(points).query(samples)
    return 500.0 * float(d1.mean() + d2.mean())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--eases-mm", default="0,18,30")
    parser.add_argument("--seed", type=int, default=4, help="the capture's (its trainer's frame, its noise)")
    args = parser.parse_args()

    from pipeline.body import load_body
    from pipeline.deform.metrics import surface_distance
    from pipeline.guidance.capture.align import align_capture
    from pipeline.guidance.capture.crop import CropSettings
    from pipeline.guidance.capture.guide import (CaptureOptions, align_settings, cropped_capture, template_samples,
                                                 transformed)
    from pipeline.guidance.capture.synthetic import CaptureRecipe, loose_top, pleated_skirt, synthetic_capture
    from pipeline.template.sewn import sew_prompt

    body = load_body()
    tee = sew_prompt("a red t-shirt", body=body)
    skirt = sew_prompt("a red knee-length skirt", body=body)
    cases = {}
    for ease_mm in (float(x) for x in args.eases_mm.split(",")):
        cases[f"t-shirt {ease_mm:g} mm looser"] = (tee, loose_top(tee.vertices, tee.faces,
                                                                  {o.label: o.loop for o in tee.openings},
                                                                  ease_m=ease_mm / 1000.0))
    loops = {o.label: o.loop for o in skirt.openings}
    cases["pleated skirt 12 cm longer"] = (skirt, pleated_skirt(skirt.vertices, loops["waist"], loops["hem"],
                                                                extra_length_m=0.12, flare_m=0.07))
    rows = {}
    print(f"{'known garment':30s} {'template mm':>11s} {'whole':>16s} {'top':>16s} {'top, scale given':>17s}")
    for name, (template, known) in cases.items():
        cloud, info = synthetic_capture(known, CaptureRecipe(gaussians=15000, seed=args.seed))
        garment, _ = cropped_capture(cloud, CropSettings())
        points = garment.means.double().numpy()
        targets = template_samples(template.vertices, template.faces, 20000, 0)
        true_scale = 1.0 / info["units_per_m"]
        row = {"template_chamfer_mm": round(1000 * surface_distance(template.vertices, template.faces,
                                                                    known.vertices_m, known.faces)["chamfer_m"], 2)}
        for label, options in (("whole", CaptureOptions(anchor="whole")), ("top", CaptureOptions()),
                               ("top_scale_given", CaptureOptions(scale=true_scale))):
            alignment = align_capture(points, targets, align_settings(options))
            aligned = transformed(garment, alignment.similarity).means.double().numpy()
            row[label] = {"scale_error_pct": round(100 * (alignment.similarity.scale / true_scale - 1), 2),
                          "chamfer_mm": round(_chamfer_mm(aligned, known), 2)}
        rows[name] = row
        cells = [f"{row[k]['scale_error_pct']:+6.1f}% {row[k]['chamfer_mm']:5.1f} mm"
                 for k in ("whole", "top", "top_scale_given")]
        print(f"{name:30s} {row['template_chamfer_mm']:11.2f} {cells[0]:>16s} {cells[1]:>16s} {cells[2]:>17s}")
    print(json.dumps({"seed": args.seed, "cases": rows}))


if __name__ == "__main__":
    main()
