"""``python -m bench.drape``: seconds per simulated frame of the drape (walk, IPC contact) for 3k / 10k garments.

Garment: a flared skirt tube from the waist to above the knee around the reference body, at about the vertex
budget; body: the 6000-triangle contact proxy. Each size settles for ``--settle`` steps, then walks for
``--frames`` frames (12 fps, 2 steps per frame); the figure is wall seconds per walked frame. Baseline, same run
and mesh: one contact-free implicit step (the garment falling freely: elasticity + sparse solve only), so the ratio
says what contact, CCD and the extra Newton iterations cost. Last line: one JSON object.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time

import numpy as np

from pipeline.body import load_body
from pipeline.drape.contact import ContactScene
from pipeline.drape.drape import DrapeConfig, DrapeRequest, drape_garment
from pipeline.drape.elastic import ClothElasticity, build_rest
from pipeline.drape.solver import ClothSolver
from tests.drape.garments import skirt_around

SIZES = {3000: (100, 30), 10000: (200, 50)}


def free_step_seconds(vertices, faces, config: DrapeConfig) -> float:
    """One implicit step with the body far away (no contact): the elastic + linear-solve floor."""
    far_body = np.array([[0.0, -10.0, 0.0], [0.1, -10.0, 0.0], [0.0, -10.0, 0.1]])
    elastic = ClothElasticity(build_rest(vertices, faces, config.density_kg_m2), config.material)
    scene = ContactScene.build(vertices, faces, far_body, np.array([[0, 1, 2]]), config.solver.dhat_m)
    solver = ClothSolver(elastic, scene, vertices, far_body, config.solver)
    solver.step(far_body, 1 / 24)  # warm-up
    started = time.perf_counter()
    solver.step(far_body, 1 / 24)
    return time.perf_counter() - started


def run(budget: int, frames: int, settle: int) -> dict:
    body = load_body()
    around, rings = SIZES[budget]
    vertices, faces = skirt_around(body.vertices, body.landmarks["waist"][1], body.landmarks["knee_l"][1] + 0.1, around, rings)
    config = dataclasses.replace(DrapeConfig(), settle_steps=settle)
    marks: dict[str, float] = {}

    def progress(fraction: float, message: str) -> None:
        if message == "settling" or "rest" not in marks:
            marks["rest"] = time.perf_counter()

    started = time.perf_counter()
    result = drape_garment(vertices, faces, DrapeRequest(motion="walk", seconds=frames / config.fps), config, progress)
    total = time.perf_counter() - started
    walk = (time.perf_counter() - marks["rest"]) / frames
    baseline = free_step_seconds(vertices, faces, config)
    return {
        "garment_vertices": len(vertices),
        "s_per_frame": round(walk, 2),
        "free_step_s": round(baseline, 3),
        "ratio": round(walk / baseline, 1),
        "total_s": round(total, 1),
        "newton_iterations": result.summary["newton_iterations"],
        "max_intersections": result.summary["max_garment_body_intersections"] + result.summary["max_garment_self_intersections"],
        "min_distance_m": result.summary["min_distance_m"],
    }


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--sizes", type=int, nargs="+", default=list(SIZES))
    parser.add_argument("--frames", type=int, default=2)
    parser.add_argument("--settle", type=int, default=2)
    args = parser.parse_args()
    rows = {str(b): run(b, args.frames, args.settle) for b in args.sizes}
    print("| garment vertices | s / frame (walk) | free step (baseline) | ratio | Newton its | intersections | min dist |")
    print("|---|---|---|---|---|---|---|")
    for r in rows.values():
        print(f"| {r['garment_vertices']} | {r['s_per_frame']} | {r['free_step_s']} | {r['ratio']} | "
              f"{r['newton_iterations']} | {r['max_intersections']} | {r['min_distance_m']} |")
    print(json.dumps({"drape": rows}))


if __name__ == "__main__":
    main()
