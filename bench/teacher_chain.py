"""The chain scored against the embedded guide's teacher, per garment kind and seed (``bench.deform --teacher``,
``bench.texture --teacher``).

Each case: the prompt of ``pipeline.pattern.design.KIND_EXAMPLES[kind]``, its field template (the distance-field
template at the preset's budget: seconds, where a sewn one costs 20-60 s), the embedded guide built on it, and then
either the splats stage (``--splats``: the real chain) or the teacher's own renders written as ``views.npz`` (what
perfect Gaussians would give: isolates the deformer), then the deform and texture stages of the preset. Scored:
Chamfer (mm) and normal angle (deg) of template, coarse and fine to the teacher; the texture's PSNR against the
teacher's albedo in the garment's UVs (and a flat colour's); each stage's seconds; each stage's ``kept_input``.
"""

from __future__ import annotations

import json
import os
import tempfile
import time
from pathlib import Path

import numpy as np

TEACHER_VIEW_PX = 256
FOV_DEG = 40.0


def make_job(folder: Path, prompt: str, seed: int, preset: str) -> dict:
    """spec.json and the field template of ``prompt`` in ``folder``; returns its seconds and the template's size."""
    from pipeline.body import load_body
    from pipeline.parse.parser import parse_prompt
    from pipeline.presets import get_preset
    from pipeline.template.build import build_template
    from pipeline.template.io import write_openings, write_template_ply

    started = time.perf_counter()
    spec = parse_prompt(prompt)
    template = build_template(spec, seed, get_preset(preset).template, load_body())
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "spec.json").write_text(spec.to_json())
    write_template_ply(folder / "template.ply", template.vertices, template.faces)
    write_openings(folder / "template.openings.json", spec.category, template.openings)
    return {"template_s": round(time.perf_counter() - started, 2), "template_vertices": int(len(template.vertices)),
            "details": list(spec.details), "category": spec.category}


def teacher_views(folder: Path, seed: int, preset: str) -> float:
    """Write the teacher's renders of the 24 views as views.npz; returns the seconds."""
    from pipeline.presets import get_preset
    from pipeline.render.cameras import paper_views
    from pipeline.splats.optimize import Framing
    from pipeline.splats.stage import load_scene
    from pipeline.splats.views import write_views_npz
    from pipeline.guidance.registry import guidance_from_job

    started = time.perf_counter()
    scene = load_scene(folder, seed)
    guide = guidance_from_job({}, scene, get_preset(preset))
    framing = Framing.of(np.asarray(scene.vertices_m), FOV_DEG)
    cameras = paper_views(framing.distance_m, FOV_DEG, TEACHER_VIEW_PX, target=framing.center_m)
    views = guide.render_targets(cameras)
    normals = views.normals / views.normals.norm(dim=-1, keepdim=True).clamp_min(1e-6)
    write_views_npz(folder / "views.npz", cameras, views.rgb, views.alpha, 0.5, normals * (views.alpha[..., None] > 0),
                    views.depth)
    return round(time.perf_counter() - started, 2)


def run_case(kind: str, seed: int, preset: str, splats: bool, root: Path) -> dict:
    """One kind and seed through the chain; its figures."""
    from pipeline.pattern.design import KIND_EXAMPLES
    from pipeline.registry import get_stage
    from pipeline.runner import run_one_stage
    from pipeline.stage import JobParams

    prompt = KIND_EXAMPLES[kind]
    folder = root / f"{kind.replace(' ', '_')}_{seed}"
    row: dict = {"kind": kind, "prompt": prompt, "seed": seed, **make_job(folder, prompt, seed, preset)}
    params = JobParams(prompt=prompt, seed=seed, preset=preset)
    if splats:
        started = time.perf_counter()
        run_one_stage(get_stage("splats"), folder, params)
        row["splats_s"] = round(time.perf_counter() - started, 2)
    else:
        row["teacher_views_s"] = teacher_views(folder, seed, preset)
    for stage in ("deform", "texture"):
        started = time.perf_counter()
        run_one_stage(get_stage(stage), folder, params)
        row[f"{stage}_s"] = round(time.perf_counter() - started, 2)
    metrics = json.loads((folder / "metrics.json").read_text())
    if splats:
        s = metrics["splats"]
        row["splats"] = {k: s.get(k) for k in ("heldout_psnr_db", "mask_iou", "kept_input")}
    d, t = metrics["deform"], metrics["texture"]
    row["teacher"] = d.get("teacher", {})
    row["deform_kept_input"] = d.get("kept_input")
    row["self_check"] = d.get("self_check", {})
    row["texture"] = {**t.get("teacher", {}), "held_out_psnr_db": t.get("held_out_psnr_db")}
    return row


def run_table(kinds: list[str], seeds: list[int], preset: str, splats: bool) -> dict:
    """Every kind x seed; prints one line per case and returns the figures."""
    figures: dict = {"preset": preset, "template": "field", "views": "splats stage" if splats else "teacher renders",
                     "seeds": seeds, "load_average": list(os.getloadavg()), "cases": []}
    print(f"{'kind':<18} {'seed':>4} {'CD tmpl':>7} {'coarse':>7} {'fine':>7} {'NA tmpl':>7} {'fine':>6} {'kept':>5} "
          f"{'tex dB':>6} {'flat dB':>7} {'deform s':>8} {'texture s':>9}")
    with tempfile.TemporaryDirectory() as root:
        for kind in kinds:
            for seed in seeds:
                row = run_case(kind, seed, preset, splats, Path(root))
                figures["cases"].append(row)
                t, x = row["teacher"], row["texture"]
                print(f"{kind:<18} {seed:>4} {t['template']['chamfer_mm']:7.2f} {t['coarse']['chamfer_mm']:7.2f} "
                      f"{t['fine']['chamfer_mm']:7.2f} {t['template']['normal_angle_deg']:7.2f} "
                      f"{t['fine']['normal_angle_deg']:6.2f} {str(row['deform_kept_input'])[0]:>5} "
                      f"{x.get('psnr_vs_albedo_db', float('nan')):6.2f} "
                      f"{x.get('flat_colour_psnr_vs_albedo_db', float('nan')):7.2f} {row['deform_s']:8.1f} "
                      f"{row['texture_s']:9.1f}", flush=True)
    figures["load_average_end"] = list(os.getloadavg())
    return figures


def add_arguments(parser) -> None:
    """The ``--teacher`` options shared by bench.deform and bench.texture."""
    parser.add_argument("--teacher", action="store_true", help="the chain scored against the embedded teacher, "
                        "per garment kind x seed (bench/teacher_chain.py)")
    parser.add_argument("--kinds", default="", help="with --teacher: comma-separated KINDS (default: all)")
    parser.add_argument("--teacher-seeds", default="0,1,2", help="with --teacher: job seeds")
    parser.add_argument("--splats", action="store_true", help="with --teacher: the real splats stage makes the views")


def main_teacher(args) -> None:
    from pipeline.pattern.design import KINDS

    kinds = [k.strip() for k in args.kinds.split(",") if k.strip()] or list(KINDS)
    if unknown := set(kinds) - set(KINDS):
        raise SystemExit(f"--kinds: unknown {sorted(unknown)}; expected some of {', '.join(KINDS)}")
    seeds = [int(s) for s in args.teacher_seeds.split(",") if s.strip()]
    print(json.dumps(run_table(kinds, seeds, getattr(args, "preset", "draft"), args.splats), default=float))
