"""``python -m bench.deform``: the deformer's accuracy, its hole-loss ablation and its speed.

For each case a real template (pipeline.template, the preset's budget) is the starting mesh, and the *known
garment* is that template subdivided and displaced (hem flare, pleats, a fold; pipeline.deform.known_garment),
rendered to the paper's 24 views as mask, camera-facing normals and shaded RGB with the openings lidded (as blurry
Gaussians show them): the guidance the splats stage would deliver.

- accuracy: Chamfer distance and normal consistency to the known garment, of the template, the coarse mesh, the
  fine mesh before the output's Taubin smoothing and the written fine mesh (the issue asks for a Chamfer cut of
  at least 60% and higher normal consistency);
- ablation: the whole stage once per variant: ``on`` (the preset), ``off`` (``deform.off=hole``) and
  ``straight`` (the hole loss with the straight-through gradient only, the paper's form, no rim gradients); for
  each opening the perimeter of the fine mesh over the coarse mesh's, and the hole-mask IoU (pixels where the
  surface faces away from the camera, fine vs coarse, 24 views);
- gradient reach: on the ``off`` variant's fine mesh, against the coarse mesh's hole masks, how far the hole
  loss's descent direction points each opening's rim outward, with and without the rim (silhouette) gradients;
- ``--study``: from one coarse mesh, the fine stage with the hole loss off and each other loss off in turn, to
  see which loss shrinks the openings;
- speed: stage wall and CPU seconds, coarse and fine split.

Last line: one JSON object.
"""

from __future__ import annotations

import pipeline.render  # noqa: F401  (sets passive OpenMP waiting before torch loads)

import argparse
import contextlib
import json
import os
import shutil
import tempfile
import time
from collections.abc import Callable, Iterator
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch
import trimesh

import pipeline.deform.stage as deform_stage
from bench import teacher_chain
from pipeline.deform.fine import facing_away_masks, hole_image, run_fine
from pipeline.deform.frame import UnitFrame
from pipeline.deform.guidance import Guidance, read_views, resize_guidance, write_views
from pipeline.deform.hole import hole_loss
from pipeline.deform.io import read_garment
from pipeline.deform.known_garment import detailed_garment, render_guidance
from pipeline.deform.mesh_state import DeformMesh
from pipeline.deform.metrics import loop_perimeter, mask_iou, surface_distance
from pipeline.deform.render_ops import render_geometry
from pipeline.presets import DeformConfig, get_preset
from pipeline.stage import JobParams, StageContext

GUIDANCE_PX = 192
FOV_DEG = 30.0
SHRINK_RATIO = 0.95
"""An opening counts as shrunk when its perimeter falls below this share of the coarse mesh's."""
CLOSING_IOU = 0.8
"""...or when the facing-away (hole) pixels keep less than this IoU with the coarse mesh's."""
VARIANTS = ("on", "off", "straight")
STUDY_LOSSES = ("mask", "normal_consistency", "laplacian", "shading", "normal")


def make_case(category: str, preset: str, workdir: Path) -> dict:
    """Template, known garment and guidance of one category, written into ``workdir``."""
    from pipeline.body import load_body
    from pipeline.parse.parser import parse_prompt
    from pipeline.render.cameras import paper_views
    from pipeline.template.io import write_openings, write_template_ply
    from pipeline.template.sewn import sew_template

    spec = parse_prompt(f"a plain {category}")
    template = sew_template(spec, 0, get_preset(preset).template, load_body())
    write_template_ply(workdir / "template.ply", template.vertices, template.faces)
    write_openings(workdir / "template.openings.json", spec.category, template.openings)
    known_v, known_f = detailed_garment(template.vertices, template.faces)
    centre = 0.5 * (template.vertices.min(0) + template.vertices.max(0))
    radius = float(np.linalg.norm(template.vertices - centre, axis=1).max())
    distance = 1.1 * radius / np.sin(np.radians(FOV_DEG / 2))
    cams = paper_views(distance, FOV_DEG, GUIDANCE_PX, target=tuple(centre))
    write_views(workdir / "views.npz", render_guidance(known_v, known_f, cams))
    return {"template": (template.vertices, template.faces), "known": (known_v, known_f)}


@contextlib.contextmanager
def stage_config(edit: Callable[[DeformConfig], DeformConfig]) -> Iterator[None]:
    """Run the stage with ``edit(config)`` as its deformer config (the ablation switches still applied)."""
    original = deform_stage.deform_config
    deform_stage.deform_config = lambda ctx: edit(original(ctx))
    try:
        yield
    finally:
        deform_stage.deform_config = original


@contextlib.contextmanager
def keep_unsmoothed(store: dict) -> Iterator[None]:
    """Record the fine mesh the stage hands to its output smoothing (to measure what the smoothing changes)."""
    original = deform_stage.taubin_smooth

    def recording(verts, faces, *args, **kwargs):
        store["verts_unit"], store["faces"] = np.array(verts), np.array(faces)
        return original(verts, faces, *args, **kwargs)

    deform_stage.taubin_smooth = recording
    try:
        yield
    finally:
        deform_stage.taubin_smooth = original


def run_stage(workdir: Path, preset: str, variant: str, unsmoothed: dict, seed: int = 0
              ) -> tuple[float, float, dict]:
    """Run the deform stage in ``workdir`` as ``variant``; returns wall seconds, CPU seconds and its metrics."""
    options = {"deform.off": "hole"} if variant == "off" else {}
    edit = (lambda c: replace(c, hole_edge_gradients=False)) if variant == "straight" else (lambda c: c)
    ctx = StageContext(workdir=workdir, params=JobParams("bench", seed=seed, preset=preset, options=options))
    with stage_config(edit), keep_unsmoothed(unsmoothed):
        wall, cpu = time.perf_counter(), time.process_time()
        result = deform_stage.run_deform(ctx)
        return time.perf_counter() - wall, time.process_time() - cpu, dict(result.metrics)


def load_guidance(workdir: Path, preset: str) -> Guidance:
    return resize_guidance(read_views(workdir / "views.npz"), get_preset(preset).deform.render_size_px)


def hole_figures(workdir: Path, guidance: Guidance, unsmoothed: dict | None = None) -> dict:
    """Per opening: fine/coarse perimeter ratio (also of the fine mesh before the output smoothing, which shortens
    a jagged rim); and the hole-mask IoU, fine vs coarse, over the 24 views."""
    coarse_v, coarse_f, coarse_open = read_garment(workdir / "coarse.ply", workdir / "coarse.openings.json")
    fine_v, fine_f, fine_open = read_garment(workdir / "fine.ply", workdir / "fine.openings.json")
    frame = UnitFrame.fit(coarse_v)
    masks = [
        facing_away_masks(DeformMesh(frame.to_unit(v), f, o), frame, guidance).numpy() > 0.5
        for v, f, o in ((coarse_v, coarse_f, coarse_open), (fine_v, fine_f, fine_open))
    ]
    ratios = {
        label: loop_perimeter(fine_v, fine_open[label]) / loop_perimeter(coarse_v, loop)
        for label, loop in coarse_open.items()
    }
    out = {"perimeter_ratio": ratios, "hole_iou": mask_iou(masks[1], masks[0]),
           "hole_area_ratio": float(masks[1].sum() / max(masks[0].sum(), 1))}
    if unsmoothed:
        # The fine stage keeps the coarse mesh's connectivity, so the coarse loops index the unsmoothed mesh.
        raw = UnitFrame.fit(read_garment(workdir / "template.ply", workdir / "template.openings.json")[0]).to_world(
            unsmoothed["verts_unit"])
        out["perimeter_ratio_unsmoothed"] = {
            label: loop_perimeter(raw, loop) / loop_perimeter(coarse_v, loop) for label, loop in coarse_open.items()}
    return out


def shrunk(h: dict) -> list[str]:
    labels = [k for k, r in h["perimeter_ratio"].items() if r < SHRINK_RATIO]
    return labels + (["hole-mask"] if h["hole_iou"] < CLOSING_IOU else [])


def accuracy(workdir: Path, case: dict, unsmoothed: dict) -> dict:
    known_v, known_f = case["known"]
    out = {"template": surface_distance(*case["template"], known_v, known_f)}
    for name in ("coarse", "fine"):
        mesh = trimesh.load(workdir / f"{name}.ply", process=False, force="mesh")
        out[name] = surface_distance(np.asarray(mesh.vertices), np.asarray(mesh.faces), known_v, known_f)
    if unsmoothed:
        frame = UnitFrame.fit(read_garment(workdir / "template.ply", workdir / "template.openings.json")[0])
        out["fine_unsmoothed"] = surface_distance(frame.to_world(unsmoothed["verts_unit"]), unsmoothed["faces"],
                                                  known_v, known_f)
    return out


def _outward(verts: np.ndarray, loop: np.ndarray) -> np.ndarray:
    """``[L, 3]`` unit directions in the loop's best-fit plane from its centroid to each loop vertex."""
    ring = verts[loop]
    centred = ring - ring.mean(0)
    normal = np.linalg.svd(centred, full_matrices=False)[2][-1]
    radial = centred - np.outer(centred @ normal, normal)
    return radial / np.linalg.norm(radial, axis=1, keepdims=True).clip(1e-12)


def gradient_reach(workdir: Path, guidance: Guidance, preset: str) -> dict:
    """On this workdir's fine mesh, against its coarse mesh's hole masks: per opening, the mean outward
    component of the hole loss's descent direction on the rim vertices (unit frame, x 1e3), and the rim's share
    of the whole gradient's norm, with rim gradients (``edge``) and straight-through only (``straight``)."""
    coarse_v, coarse_f, coarse_open = read_garment(workdir / "coarse.ply", workdir / "coarse.openings.json")
    fine_v, fine_f, fine_open = read_garment(workdir / "fine.ply", workdir / "fine.openings.json")
    frame = UnitFrame.fit(coarse_v)
    reference = facing_away_masks(DeformMesh(frame.to_unit(coarse_v), coarse_f, coarse_open), frame, guidance)
    mesh = DeformMesh(frame.to_unit(fine_v), fine_f, fine_open)
    rim = np.concatenate(list(fine_open.values()))
    out: dict = {}
    for mode, edge in (("edge", True), ("straight", False)):
        config = replace(get_preset(preset).deform, hole_edge_gradients=edge)
        verts = torch.tensor(mesh.verts, dtype=torch.float32, requires_grad=True)
        total = 0.0
        for start in range(0, len(guidance), 8):
            views = list(range(start, min(start + 8, len(guidance))))
            render = render_geometry(frame.to_world_torch(verts), mesh.faces_torch, guidance.cameras[views], True,
                                     mesh.edges)
            loss = hole_loss(hole_image(render, config), reference[views]) * len(views) / len(guidance)
            loss.backward()
            total += float(loss.detach())
        descent = -verts.grad.double().numpy()
        norms = np.linalg.norm(descent, axis=1)
        out[mode] = {
            "loss": total,
            "rim_share": float(norms[rim].sum() / max(norms.sum(), 1e-30)),
            "outward_e3": {label: float(1e3 * (descent[loop] * _outward(mesh.verts, loop)).sum(1).mean())
                           for label, loop in fine_open.items()},
        }
    return out


def loss_study(workdir: Path, guidance: Guidance, preset: str, seed: int = 0) -> dict:
    """Fine stage from ``workdir``'s coarse mesh, hole loss off, and each other loss off in turn: perimeter
    ratios per opening (fine / coarse) and wall / CPU seconds."""
    coarse_v, coarse_f, coarse_open = read_garment(workdir / "coarse.ply", workdir / "coarse.openings.json")
    frame = UnitFrame.fit(read_garment(workdir / "template.ply", workdir / "template.openings.json")[0])
    coarse = DeformMesh(frame.to_unit(coarse_v), coarse_f, coarse_open)
    base: DeformConfig = get_preset(preset).deform
    out = {}
    for removed in ("none",) + STUDY_LOSSES:
        weights = replace(base.fine_weights, hole=0.0, **({} if removed == "none" else {removed: 0.0}))
        config = replace(base, fine_weights=weights)
        torch.manual_seed(seed)
        wall, cpu = time.perf_counter(), time.process_time()
        fine, _ = run_fine(coarse, frame, guidance, config, torch.Generator().manual_seed(seed))
        out[removed] = {
            "perimeter_ratio": {label: loop_perimeter(fine.verts, fine.openings[label]) /
                                loop_perimeter(coarse.verts, loop) for label, loop in coarse.openings.items()},
            "wall_s": time.perf_counter() - wall, "cpu_s": time.process_time() - cpu,
        }
    return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m bench.deform")
    parser.add_argument("--preset", default="draft")
    parser.add_argument("--cases", default="skirt,t-shirt,long-sleeve shirt,trousers")
    parser.add_argument("--variants", default=",".join(VARIANTS), help="on, off (no hole loss), straight")
    parser.add_argument("--keep", type=Path, default=None, help="copy each run's stage folder under this folder")
    parser.add_argument("--seeds", default="0", help="comma-separated job seeds; each variant runs once per seed")
    parser.add_argument("--study", action="store_true", help="also the fine-stage loss-off study (hole off)")
    teacher_chain.add_arguments(parser)
    args = parser.parse_args(argv)
    if args.teacher:
        teacher_chain.main_teacher(args)
        return
    variants = [v for v in args.variants.split(",") if v]
    if unknown := set(variants) - set(VARIANTS):
        parser.error(f"--variants: unknown {sorted(unknown)}; expected {', '.join(VARIANTS)}")

    seeds = [int(x) for x in args.seeds.split(",") if x]
    figures: dict = {"preset": args.preset, "seeds": seeds, "load_average": list(os.getloadavg()), "cases": {}}
    for category in args.cases.split(","):
        row: dict = {"variants": {}}
        runs = [(v, seed) for seed in seeds for v in variants]
        name = {run: run[0] if len(seeds) == 1 else f"{run[0]}@{run[1]}" for run in runs}
        with tempfile.TemporaryDirectory() as root:
            dirs = {run: Path(root) / name[run] for run in runs}
            for d in dirs.values():
                d.mkdir()
            first = dirs[runs[0]]
            case = make_case(category, args.preset, first)
            for d in dirs.values():
                if d != first:
                    for file in ("template.ply", "template.openings.json", "views.npz"):
                        (d / file).write_bytes((first / file).read_bytes())
            guidance = load_guidance(first, args.preset)
            for run, d in dirs.items():
                unsmoothed: dict = {}
                wall, cpu, metrics = run_stage(d, args.preset, run[0], unsmoothed, run[1])
                acc = accuracy(d, case, unsmoothed)
                result = {
                    "stage_wall_s": round(wall, 2), "stage_cpu_s": round(cpu, 2),
                    "coarse_s": metrics["coarse_seconds"], "fine_s": metrics["fine_seconds"],
                    "chamfer_m": {k: v["chamfer_m"] for k, v in acc.items()},
                    "nc": {k: v["normal_consistency"] for k, v in acc.items()},
                    "chamfer_cut": 1.0 - acc["fine"]["chamfer_m"] / acc["template"]["chamfer_m"],
                    "holes": hole_figures(d, guidance, unsmoothed), "fine_mesh": metrics["fine"],
                    "coarse_mesh": metrics["coarse"],
                }
                result["shrunk"] = shrunk(result["holes"])
                row["variants"][name[run]] = result
                if args.keep:
                    shutil.copytree(d, args.keep / category.replace(" ", "_") / name[run], dirs_exist_ok=True)
            off_run = ("off", seeds[0])
            if off_run in dirs:
                row["gradient_reach_on_off_mesh"] = gradient_reach(dirs[off_run], guidance, args.preset)
            if args.study:
                row["study_hole_off"] = loss_study(first, guidance, args.preset)
        figures["cases"][category] = row
        report_case(category, row)
    figures["load_average_end"] = list(os.getloadavg())
    print(json.dumps(figures, default=float))


def report_case(category: str, row: dict) -> None:
    print(f"== {category}")
    print(f"{'variant':<9} {'wall s':>7} {'cpu s':>7} {'CD tmpl':>7} {'coarse':>7} {'fine':>7} {'cut':>5} "
          f"{'NC tmpl':>7} {'NC raw':>7} {'NC fine':>7} {'IoU':>6} {'min ang':>7} {'self-x':>6}  shrunk")
    for variant, r in row["variants"].items():
        cd, nc = r["chamfer_m"], r["nc"]
        print(f"{variant:<9} {r['stage_wall_s']:7.1f} {r['stage_cpu_s']:7.1f} {cd['template'] * 1e3:7.2f} "
              f"{cd['coarse'] * 1e3:7.2f} {cd['fine'] * 1e3:7.2f} {r['chamfer_cut']:5.0%} {nc['template']:7.4f} "
              f"{nc.get('fine_unsmoothed', float('nan')):7.4f} {nc['fine']:7.4f} {r['holes']['hole_iou']:6.3f} "
              f"{r['fine_mesh']['min_angle_deg']:7.1f} {r['fine_mesh']['self_intersections']:6d}  "
              f"{','.join(r['shrunk']) or '-'}")
    labels = list(next(iter(row["variants"].values()))["holes"]["perimeter_ratio"])
    for label in labels:
        ratios = ", ".join(f"{v} {r['holes']['perimeter_ratio'][label]:.3f}"
                           f" ({r['holes'].get('perimeter_ratio_unsmoothed', {}).get(label, float('nan')):.3f})"
                           for v, r in row["variants"].items())
        print(f"  {label:<6} perimeter fine/coarse (before smoothing): {ratios}")
    if "gradient_reach_on_off_mesh" in row:
        for mode, g in row["gradient_reach_on_off_mesh"].items():
            outward = ", ".join(f"{k} {v:+.3f}" for k, v in g["outward_e3"].items())
            print(f"  hole-loss descent on the no-hole mesh, {mode:<8}: rim share {g['rim_share']:.3f}, "
                  f"outward x1e3: {outward}")
    for removed, s in row.get("study_hole_off", {}).items():
        ratios = ", ".join(f"{k} {v:.3f}" for k, v in s["perimeter_ratio"].items())
        print(f"  study, hole off, {removed:<18} off: {ratios}  ({s['cpu_s']:.1f} cpu s)")


if __name__ == "__main__":
    main()
