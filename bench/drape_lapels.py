"""``python -m bench.drape_lapels``: how far a sewn garment's lapels lift off its fronts in the drape, with and
without the pressed creases carried through ``template.panels.npz`` (``pipeline.drape.interfacing.face_bend_scale``).

For each prompt and seed the template stage's sewn garment (draft preset, reference body) is written to a folder as
the template stage writes it, and its own mesh draped at rest (``--seconds``, 12 fps, after the 0.5 s settle)
twice: with the creases the drape stage reads back from that folder, and with the fabric's bending everywhere.
Lift: each lapel vertex's distance to the surface of the fronts (both lapels' vertices together; median / 95th
percentile / max, mm), as sewn and after each drape. Last line: one JSON object.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np

from pipeline.body import load_body
from pipeline.drape.drape import DrapeConfig, DrapeRequest, drape_garment
from pipeline.drape.interfacing import face_bend_scale
from pipeline.parse.parser import parse_prompt
from pipeline.presets import get_preset
from pipeline.template.io import write_template_ply
from pipeline.template.sewn import sew_template, write_sewn_extras

PROMPTS = ("a black blazer with notched lapels", "a long wool coat", "a navy double-breasted wool coat")


def lapel_lift_mm(template, vertices_m: np.ndarray) -> dict[str, float]:
    """Median, 95th percentile and max distance (mm) of the lapels' vertices to the fronts' surface."""
    import trimesh

    face_panel = template.sewn.garment.face_panel

    def faces_of(names: tuple[str, ...]) -> np.ndarray:
        return template.faces[np.isin(face_panel, [template.pattern.panel_index(n) for n in names])]

    lapels = np.unique(faces_of(("lapel_l", "lapel_r")))
    fronts = trimesh.Trimesh(vertices_m, faces_of(("front_l", "front_r")), process=False)
    lift = trimesh.proximity.closest_point(fronts, vertices_m[lapels])[1] * 1000.0
    return {"p50": round(float(np.median(lift)), 1), "p95": round(float(np.percentile(lift, 95)), 1),
            "max": round(float(lift.max()), 1)}


def measure(prompt: str, seed: int, seconds: float) -> dict:
    template = sew_template(parse_prompt(prompt), seed, get_preset("draft").template, load_body())
    row: dict = {"prompt": prompt, "seed": seed, "sewn": lapel_lift_mm(template, template.vertices)}
    with tempfile.TemporaryDirectory() as folder:
        write_template_ply(Path(folder) / "template.ply", template.vertices, template.faces)
        write_sewn_extras(Path(folder), template)
        bend = face_bend_scale(Path(folder), template.vertices, template.faces)
    request, config = DrapeRequest(motion="rest", seconds=seconds), DrapeConfig(fps=12.0)
    for name, scale in (("creased", bend), ("plain", None)):
        started = time.perf_counter()
        result = drape_garment(template.vertices, template.faces, request, config, face_bend_scale=scale)
        row[name] = {**lapel_lift_mm(template, result.rest_garment_m), "faces": result.summary["creased_faces"],
                     "seconds": round(time.perf_counter() - started, 1)}
    print(row, flush=True)
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--prompts", nargs="+", default=list(PROMPTS))
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1])
    parser.add_argument("--seconds", type=float, default=0.25, help="rest after the settle (s)")
    args = parser.parse_args()
    rows = [measure(prompt, seed, args.seconds) for prompt in args.prompts for seed in args.seeds]
    print(json.dumps(rows))


if __name__ == "__main__":
    main()
