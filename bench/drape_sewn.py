"""``python -m bench.drape_sewn``: sewn garments draped and walked, the drape as a job runs it against its previous
setting.

For each kind and seed, the template stage's sewn garment (draft preset, reference body) is draped with a walk of
``--seconds`` at 24 fps (0.5 s settle first), every frame judged by ipctk. New: the contact radius from the
garment's edge lengths, raised near the body's sharp edges (``pipeline.drape.drape.contact_radius_m``), each walk
frame's substeps from the body's speed (``motion_substeps``), the interfaced waistband kept stiffer and the lapels'
and collar's pressed creases softer (``pipeline.drape.interfacing``; both settings have the creases). Previous, same run, same sewn garment: the drape before session 11 (the radius
from the edges alone, 4 substeps a frame and re-runs of failing ones). ``band stretch``: the waistband's
95th-percentile edge length at rest on the body over its length as sewn. ``--job DIR``: a job folder's garment
instead (its most refined mesh, welded, with its interfacing and creases, as the drape stage reads it); no band stretch. Warm
kernel cache assumed. Last line: one JSON object.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import time
from pathlib import Path

import numpy as np

from pipeline.body import load_body
from pipeline.drape.checks import mesh_edges
from pipeline.drape.drape import DrapeConfig, DrapeRequest, drape_garment
from pipeline.errors import PipelineError
from pipeline.parse.parser import parse_prompt
from pipeline.pattern.design import KIND_EXAMPLES
from pipeline.pattern.sewing import interfacing_scale
from pipeline.presets import get_preset
from pipeline.template.sewn import sew_template, template_bend_scale

KINDS = ("trousers", "jeans", "shorts", "dress", "tiered skirt", "pleated skirt", "t-shirt", "shirt", "hoodie", "coat")
PREVIOUS = DrapeConfig(sharp_body_edges=False, body_step_m=math.inf)


def band_stretch(template, draped_m: np.ndarray) -> float | None:
    band = interfacing_scale(template.pattern)[template.sewn.garment.face_panel] > 1.0
    if not band.any():
        return None
    edges = mesh_edges(template.faces[band])
    rest = np.linalg.norm(template.vertices[edges[:, 1]] - template.vertices[edges[:, 0]], axis=1)
    return float(np.percentile(np.linalg.norm(draped_m[edges[:, 1]] - draped_m[edges[:, 0]], axis=1) / rest, 95))


def drape_once(template, seconds: float, new: bool) -> dict:
    scale = interfacing_scale(template.pattern)[template.sewn.garment.face_panel]
    row = drape_mesh(template.vertices, template.faces, DrapeRequest(motion="walk", seconds=seconds),
                     DrapeConfig() if new else PREVIOUS, scale, template_bend_scale(template))
    if "result" in row:
        stretch = band_stretch(template, row.pop("result").rest_garment_m)
        row["band_stretch"] = None if stretch is None else round(stretch, 4)
    return row


def drape_mesh(vertices, faces, request: DrapeRequest, config: DrapeConfig, scale, bend) -> dict:
    started = time.perf_counter()
    try:
        result = drape_garment(vertices, faces, request, config, face_stretch_scale=scale, face_bend_scale=bend)
    except PipelineError as exc:
        return {"ok": False, "seconds": round(time.perf_counter() - started, 1), "error": str(exc)[:90]}
    s = result.summary
    return {"ok": True, "seconds": round(time.perf_counter() - started, 1), "contact_radius_m": s["contact_radius_m"],
            "refined_frames": s["refined_frames"], "max_substeps": s["max_substeps"],
            "min_distance_mm": round(1000 * s["min_distance_m"], 2), "result": result}


def drape_job(workdir: Path, seconds: float | None) -> None:
    """The drape stage's drape of a job folder's garment, new against previous (same mesh, same run)."""
    from pipeline.drape.stage import job_drape

    job = job_drape(workdir, {"drape": True, **({} if seconds is None else {"seconds": seconds})})
    request, config, vertices, faces = job.request, job.config, job.vertices_m, job.faces
    scale, bend = job.face_stretch_scale, job.face_bend_scale
    rows = {}
    for name, variant in (("new", config), ("previous", dataclasses.replace(
            PREVIOUS, material=config.material, fps=config.fps, tightness=config.tightness))):
        row = drape_mesh(vertices, faces, request, variant, scale, bend)
        row.pop("result", None)
        rows[name] = row
        print(f"{workdir} ({job.source}, {len(vertices)} vertices), {name}: {row}", flush=True)
    print(json.dumps({"job": str(workdir), "vertices": len(vertices), **rows}))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--kinds", nargs="+", default=list(KINDS))
    parser.add_argument("--seeds", nargs="+", type=int, default=[1])
    parser.add_argument("--seconds", type=float, default=None,
                        help="walk length (default 1 s; with --job, the job's default walk, 2 s)")
    parser.add_argument("--job", type=Path, help="drape this job folder's garment instead of the sewn kinds")
    args = parser.parse_args()
    if args.job is not None:
        drape_job(args.job, args.seconds)
        return
    args.seconds = 1.0 if args.seconds is None else args.seconds
    body = load_body()
    rows = []
    print("| kind | seed | vertices | new: walked | contact radius | refined frames new / previous | max substeps "
          "| band stretch | s | previous: walked | band stretch | s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for kind in args.kinds:
        for seed in args.seeds:
            try:
                template = sew_template(parse_prompt(KIND_EXAMPLES[kind]), seed, get_preset("draft").template, body)
            except PipelineError as exc:  # the template stage's failure, not the drape's: said, and the next kind
                rows.append({"kind": kind, "seed": seed, "template_error": str(exc)[:90]})
                print(f"| {kind} | {seed} | - | no template: {str(exc)[:90]} | | | | | | | | |", flush=True)
                continue
            new, old = drape_once(template, args.seconds, True), drape_once(template, args.seconds, False)
            rows.append({"kind": kind, "seed": seed, "vertices": len(template.vertices), "new": new, "previous": old})
            print(f"| {kind} | {seed} | {len(template.vertices)} | {'yes' if new['ok'] else 'no: ' + new['error']} "
                  f"| {new.get('contact_radius_m', '-')} "
                  f"| {new.get('refined_frames', '-')} / {old.get('refined_frames', '-')} "
                  f"| {new.get('max_substeps', '-')} "
                  f"| {new.get('band_stretch', '-')} | {new['seconds']} "
                  f"| {'yes' if old['ok'] else 'no: ' + old['error']} | {old.get('band_stretch', '-')} "
                  f"| {old['seconds']} |", flush=True)
    draped = [r for r in rows if "new" in r]
    print(json.dumps({"walked_new": sum(r["new"]["ok"] for r in draped),
                      "walked_previous": sum(r["previous"]["ok"] for r in draped), "garments": len(draped),
                      "no_template": [r["kind"] for r in rows if "template_error" in r],
                      "rows": rows}))


if __name__ == "__main__":
    main()
