"""``python -m bench.drape``: the drape on the cloth engine (newton Style3D) against the solver it replaced.

Garment: the sewn t-shirt at a 5k-vertex budget (and 20k with ``--sizes 5000 20000``) on the reference body
(6000-triangle contact proxy). New: ``drape_garment`` as a job runs it, 2 s walk at 24 fps (settle 0.5 s first),
every frame judged by ipctk. Baseline, same run, same fitted garment and body: the previous projected-Newton + IPC
solver (``bench/_drape_previous``) for the first ``--baseline-frames`` walk frames at 24 fps with its 2 steps per
frame; the speed-up compares those same frames of both (the walk eases in, so early frames are the old solver's
cheapest: its cost grows with the body's speed).
Warm kernel cache assumed (run once before timing). Last line: one JSON object.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from bench._drape_previous.contact import ContactScene
from bench._drape_previous.elastic import ClothElasticity, ClothMaterial, build_rest
from bench._drape_previous.solver import ClothSolver, SolverConfig
from pipeline.body import load_body
from pipeline.body.pose import bone_labels, make_proxy, pose_body
from pipeline.drape.drape import DrapeConfig, DrapeRequest, drape_garment
from pipeline.geometry.normals import outward_faces
from pipeline.drape.fit import FitConfig, pbd_fit
from pipeline.drape.motion import motion_rotations
from pipeline.presets import TemplateConfig
from pipeline.template.sewn import sew_prompt


def tshirt(size: int) -> tuple[np.ndarray, np.ndarray]:
    """The sewn t-shirt at a vertex budget of ``size`` (3000: the draft preset's own; it lands a little under)."""
    template = sew_prompt("a red t-shirt", config=TemplateConfig(vertex_budget=size))
    return template.vertices, template.faces


def new_engine(vertices, faces, seconds: float) -> dict:
    marks: dict[str, float] = {}
    frame_done: list[float] = []

    def progress(fraction: float, message: str) -> None:
        now = time.perf_counter()
        marks.setdefault(message.split()[0], now)
        if message.startswith("frame "):
            frame_done.append(now)

    started = time.perf_counter()
    result = drape_garment(vertices, faces, DrapeRequest(motion="walk", seconds=seconds), DrapeConfig(), progress)
    done = time.perf_counter()
    s = result.summary
    walked = s["frames"] - 1
    return {
        "frame_s": [round(b - a, 3) for a, b in zip(frame_done[:-1], frame_done[1:])],  # frames 2..N
        "total_s": round(done - started, 1),
        "s_per_frame": round((done - marks["frame"]) / walked, 3) if walked > 1 else None,
        "settle_s": round(marks["frame"] - marks["settling"], 1),
        "frames": s["frames"],
        "refined_frames": s["refined_frames"],
        "intersections": s["max_garment_body_intersections"] + s["max_garment_self_intersections"],
        "min_distance_m": s["min_distance_m"],
        "max_stretch": s["max_stretch"],
    }


def previous_solver(vertices, faces, frames: int, fps: float = 24.0, substeps: int = 2) -> dict:
    """The replaced solver, as its drape ran it: PBD fit, IPC scene, ``substeps`` implicit steps per frame."""
    body = load_body()
    rotations = motion_rotations("walk", bone_labels(), fps, frames / fps)
    posed = pose_body(rotations)
    proxy = make_proxy(posed.vertices_m[0], posed.faces, 6000)
    body_frames = proxy.apply(posed.vertices_m)
    body_faces = outward_faces(body_frames[0], proxy.faces)
    fitted, _ = pbd_fit(vertices, faces, body_frames[0], body_faces, FitConfig())
    config = SolverConfig()
    scene = ContactScene.build(fitted, faces, body_frames[0], body_faces, config.dhat_m)
    elastic = ClothElasticity(build_rest(vertices, faces, 0.2), ClothMaterial())
    solver = ClothSolver(elastic, scene, fitted, body_frames[0], config)
    h = 1.0 / (fps * substeps)
    frame_s = []
    for f in range(1, frames + 1):
        started = time.perf_counter()
        for s in range(1, substeps + 1):
            solver.step(body_frames[f - 1] + (body_frames[f] - body_frames[f - 1]) * (s / substeps), h)
        frame_s.append(round(time.perf_counter() - started, 2))
    del body
    return {"s_per_frame": round(float(np.mean(frame_s)), 2), "frame_s": frame_s, "frames": frames}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--sizes", type=int, nargs="+", default=[5000])
    parser.add_argument("--seconds", type=float, default=2.0)
    parser.add_argument("--baseline-frames", type=int, default=4)
    args = parser.parse_args()
    rows = {}
    for size in args.sizes:
        vertices, faces = tshirt(size)
        row = {"garment_vertices": len(vertices), "new": new_engine(vertices, faces, args.seconds)}
        if args.baseline_frames > 0:
            row["previous"] = previous_solver(vertices, faces, args.baseline_frames)
            k = args.baseline_frames
            # the new run's frames 2..k+1 against the old 1..k: the old solver's cheapest frames, so a conservative ratio
            matched_new = sum(row["new"]["frame_s"][:k])
            row["new"]["matched_s_per_frame"] = round(matched_new / k, 3)
            row["speedup_per_frame"] = round(sum(row["previous"]["frame_s"]) / matched_new, 1)
        rows[str(size)] = row
    print("| garment vertices | total (2 s walk, 24 fps) | s / frame new | settle | previous s / frame | speed-up "
          "| refined frames | intersections | min dist | max stretch |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows.values():
        n, p = r["new"], r.get("previous", {})
        print(f"| {r['garment_vertices']} | {n['total_s']} s | {n['s_per_frame']} | {n['settle_s']} s | "
              f"{p.get('s_per_frame', '-')} | {r.get('speedup_per_frame', '-')}x | {n['refined_frames']} | "
              f"{n['intersections']} | {n['min_distance_m']} | {n['max_stretch']} |")
    print(json.dumps({"drape": rows}))


if __name__ == "__main__":
    main()
