"""``python -m bench.drape_sewn``: sewn garments draped and walked, the drape as a job runs it against its previous
setting.

For each kind and seed, the template stage's sewn garment (draft preset, reference body) is draped with a walk of
``--seconds`` at 24 fps (0.5 s settle first), every frame judged by ipctk. New: the contact radius from the
garment's edge lengths (``pipeline.drape.drape.contact_radius_m``) and the interfaced waistband kept stiffer
(``pipeline.drape.interfacing``). Previous, same run, same sewn garment: the engine's 3 mm contact radius and one
stiffness everywhere. ``band stretch``: the waistband's 95th-percentile edge length at rest on the body over its
length as sewn. Warm kernel cache assumed. Last line: one JSON object.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from pipeline.body import load_body
from pipeline.drape.checks import mesh_edges
from pipeline.drape.drape import DrapeConfig, DrapeRequest, drape_garment
from pipeline.errors import PipelineError
from pipeline.parse.parser import parse_prompt
from pipeline.pattern.design import KIND_EXAMPLES
from pipeline.pattern.sewing import interfacing_scale
from pipeline.presets import get_preset
from pipeline.template.sewn import sew_template

KINDS = ("trousers", "jeans", "shorts", "dress", "tiered skirt", "pleated skirt", "t-shirt", "shirt", "hoodie", "coat")
PREVIOUS_CONTACT_RADIUS_M = 0.003


def band_stretch(template, draped_m: np.ndarray) -> float | None:
    band = interfacing_scale(template.pattern)[template.sewn.garment.face_panel] > 1.0
    if not band.any():
        return None
    edges = mesh_edges(template.faces[band])
    rest = np.linalg.norm(template.vertices[edges[:, 1]] - template.vertices[edges[:, 0]], axis=1)
    return float(np.percentile(np.linalg.norm(draped_m[edges[:, 1]] - draped_m[edges[:, 0]], axis=1) / rest, 95))


def drape_once(template, seconds: float, new: bool) -> dict:
    scale = interfacing_scale(template.pattern)[template.sewn.garment.face_panel] if new else None
    config = DrapeConfig() if new else DrapeConfig(contact_radius_m=PREVIOUS_CONTACT_RADIUS_M)
    started = time.perf_counter()
    try:
        result = drape_garment(template.vertices, template.faces, DrapeRequest(motion="walk", seconds=seconds),
                               config, face_stretch_scale=scale)
    except PipelineError as exc:
        return {"ok": False, "seconds": round(time.perf_counter() - started, 1), "error": str(exc)[:90]}
    s = result.summary
    stretch = band_stretch(template, result.rest_garment_m)
    return {"ok": True, "seconds": round(time.perf_counter() - started, 1), "contact_radius_m": s["contact_radius_m"],
            "refined_frames": s["refined_frames"], "min_distance_mm": round(1000 * s["min_distance_m"], 2),
            "band_stretch": None if stretch is None else round(stretch, 4)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--kinds", nargs="+", default=list(KINDS))
    parser.add_argument("--seeds", nargs="+", type=int, default=[1])
    parser.add_argument("--seconds", type=float, default=1.0, help="walk length (a job's default walk: 2 s)")
    args = parser.parse_args()
    body = load_body()
    rows = []
    print("| kind | seed | vertices | new: walked | contact radius | refined frames | band stretch | s "
          "| previous: walked | band stretch | s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for kind in args.kinds:
        for seed in args.seeds:
            template = sew_template(parse_prompt(KIND_EXAMPLES[kind]), seed, get_preset("draft").template, body)
            new, old = drape_once(template, args.seconds, True), drape_once(template, args.seconds, False)
            rows.append({"kind": kind, "seed": seed, "vertices": len(template.vertices), "new": new, "previous": old})
            print(f"| {kind} | {seed} | {len(template.vertices)} | {'yes' if new['ok'] else 'no: ' + new['error']} "
                  f"| {new.get('contact_radius_m', '-')} | {new.get('refined_frames', '-')} "
                  f"| {new.get('band_stretch', '-')} | {new['seconds']} "
                  f"| {'yes' if old['ok'] else 'no: ' + old['error']} | {old.get('band_stretch', '-')} "
                  f"| {old['seconds']} |", flush=True)
    print(json.dumps({"walked_new": sum(r["new"]["ok"] for r in rows),
                      "walked_previous": sum(r["previous"]["ok"] for r in rows), "garments": len(rows),
                      "rows": rows}))


if __name__ == "__main__":
    main()
