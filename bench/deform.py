"""``python -m bench.deform``: the deformer's accuracy, its hole-loss ablation and its speed.

For each case a real template (pipeline.template, draft budget) is the starting mesh, and the *known garment* is
that template subdivided and displaced (hem flare, pleats, a fold; pipeline.deform.known_garment), rendered to the
paper's 24 views as mask, camera-facing normals and shaded RGB: the guidance the splats stage would deliver.

- accuracy: Chamfer distance and normal consistency to the known garment, of the template, the coarse and the
  fine mesh (the issue asks for a Chamfer cut of at least 60% and higher normal consistency);
- ablation: the whole stage again with the hole loss off; for each opening the perimeter change from the coarse
  mesh, and the hole-mask IoU (pixels where the surface faces away from the camera, fine vs coarse, 24 views);
- speed: stage wall and CPU seconds; per-step cost of the fine stage's covered-pixel render against a baseline
  in the same run, the same step through the renderer's dense ``interpolate`` images.

Last line: one JSON object.
"""

from __future__ import annotations

import pipeline.render  # noqa: F401  (sets passive OpenMP waiting before torch loads)

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
import torch
import trimesh

from pipeline.deform.fine import facing_away_masks
from pipeline.deform.frame import UnitFrame
from pipeline.deform.guidance import resize_guidance, write_views
from pipeline.deform.io import read_garment
from pipeline.deform.known_garment import detailed_garment, render_guidance
from pipeline.deform.mesh_state import DeformMesh
from pipeline.deform.metrics import loop_perimeter, mask_iou, surface_distance
from pipeline.deform.stage import run_deform
from pipeline.presets import get_preset
from pipeline.stage import JobParams, StageContext

GUIDANCE_PX = 192
FOV_DEG = 30.0
SHRINK_RATIO = 0.95
"""An opening counts as shrunk when its perimeter falls below this share of the coarse mesh's."""
CLOSING_IOU = 0.8
"""...or when the facing-away (hole) pixels keep less than this IoU with the coarse mesh's."""


def make_case(category: str, preset: str, workdir: Path) -> dict:
    """Template, known garment and guidance of one category, written into ``workdir``."""
    from pipeline.body import load_body
    from pipeline.parse.parser import parse_prompt
    from pipeline.template.build import build_template
    from pipeline.template.io import write_openings, write_template_ply

    spec = parse_prompt(f"a plain {category}")
    template = build_template(spec, 0, get_preset(preset).template, load_body())
    write_template_ply(workdir / "template.ply", template.vertices, template.faces)
    write_openings(workdir / "template.openings.json", spec.category, template.openings)
    known_v, known_f = detailed_garment(template.vertices, template.faces)
    centre = 0.5 * (template.vertices.min(0) + template.vertices.max(0))
    radius = float(np.linalg.norm(template.vertices - centre, axis=1).max())
    distance = 1.1 * radius / np.sin(np.radians(FOV_DEG / 2))
    from pipeline.render.cameras import paper_views

    cams = paper_views(distance, FOV_DEG, GUIDANCE_PX, target=tuple(centre))
    write_views(workdir / "views.npz", render_guidance(known_v, known_f, cams))
    return {"template": (template.vertices, template.faces), "known": (known_v, known_f)}


def run_stage(workdir: Path, preset: str, options: dict) -> tuple[float, float, dict]:
    """Run the deform stage in ``workdir``; returns wall seconds, CPU seconds and its metrics."""
    ctx = StageContext(workdir=workdir, params=JobParams("bench", seed=0, preset=preset, options=options))
    wall, cpu = time.perf_counter(), time.process_time()
    result = run_deform(ctx)
    return time.perf_counter() - wall, time.process_time() - cpu, dict(result.metrics)


def hole_figures(workdir: Path, preset: str) -> dict:
    """Per opening: fine/coarse perimeter ratio; and the hole-mask IoU, fine vs coarse, over the 24 views."""
    from pipeline.deform.guidance import read_views

    coarse_v, coarse_f, coarse_open = read_garment(workdir / "coarse.ply", workdir / "coarse.openings.json")
    fine_v, fine_f, fine_open = read_garment(workdir / "fine.ply", workdir / "fine.openings.json")
    guidance = resize_guidance(read_views(workdir / "views.npz"), get_preset(preset).deform.render_size_px)
    frame = UnitFrame.fit(coarse_v)
    masks = [
        facing_away_masks(DeformMesh(frame.to_unit(v), f, o), frame, guidance).numpy() > 0.5
        for v, f, o in ((coarse_v, coarse_f, coarse_open), (fine_v, fine_f, fine_open))
    ]
    ratios = {
        label: loop_perimeter(fine_v, fine_open[label]) / loop_perimeter(coarse_v, loop)
        for label, loop in coarse_open.items()
    }
    return {"perimeter_ratio": ratios, "hole_iou": mask_iou(masks[1], masks[0]),
            "hole_area_ratio": float(masks[1].sum() / max(masks[0].sum(), 1))}


def accuracy(workdir: Path, case: dict) -> dict:
    known_v, known_f = case["known"]
    out = {"template": surface_distance(*case["template"], known_v, known_f)}
    for name in ("coarse", "fine"):
        mesh = trimesh.load(workdir / f"{name}.ply", process=False, force="mesh")
        out[name] = surface_distance(np.asarray(mesh.vertices), np.asarray(mesh.faces), known_v, known_f)
    return out


def step_costs(workdir: Path, preset: str, repeats: int) -> dict:
    """Median seconds of one fine-stage render + backward: covered-pixel path vs dense-image baseline."""
    from pipeline.deform.guidance import read_views
    from pipeline.deform.render_ops import edge_topology, render_geometry
    from pipeline.render.antialias import antialias
    from pipeline.render.mesh_raster import interpolate, rasterize
    from pipeline.render.mesh_views import vertex_normals

    config = get_preset(preset).deform
    verts, faces, _ = read_garment(workdir / "fine.ply", workdir / "fine.openings.json")
    guidance = resize_guidance(read_views(workdir / "views.npz"), config.render_size_px)
    cams = guidance.cameras[list(range(config.fine_views_per_step))]
    x = torch.tensor(verts, dtype=torch.float32, requires_grad=True)
    f = torch.tensor(faces)

    edges = edge_topology(f)

    def ours() -> None:
        r = render_geometry(x, f, cams, True, edges)
        (r.mask.sum() + r.normals.sum() + r.positions.sum()).backward()

    def dense() -> None:
        raster = rasterize(x, f, cameras=cams)
        mask = antialias(raster.coverage[..., None], raster, topology=edges)
        n = interpolate(vertex_normals(x, f), raster)
        n = n / n.norm(dim=-1, keepdim=True).clamp_min(1e-12)
        (mask.sum() + n.sum() + interpolate(x, raster).sum()).backward()

    def median(fn) -> float:
        fn()
        times = []
        for _ in range(repeats):
            t = time.perf_counter()
            fn()
            times.append(time.perf_counter() - t)
        return statistics.median(times)

    return {"fine_step_s": median(ours), "fine_step_dense_s": median(dense)}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m bench.deform")
    parser.add_argument("--preset", default="draft")
    parser.add_argument("--cases", default="skirt,t-shirt")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)

    figures: dict = {"preset": args.preset, "cases": {}}
    rows = []
    for category in args.cases.split(","):
        with tempfile.TemporaryDirectory() as on, tempfile.TemporaryDirectory() as off:
            on_dir, off_dir = Path(on), Path(off)
            case = make_case(category, args.preset, on_dir)
            for name in ("template.ply", "template.openings.json", "views.npz"):
                (off_dir / name).write_bytes((on_dir / name).read_bytes())
            wall, cpu, metrics = run_stage(on_dir, args.preset, {})
            acc = accuracy(on_dir, case)
            holes_on = hole_figures(on_dir, args.preset)
            _, _, _ = run_stage(off_dir, args.preset, {"deform.off": "hole"})
            holes_off = hole_figures(off_dir, args.preset)
            steps = step_costs(on_dir, args.preset, args.repeats)
        cut = 1.0 - acc["fine"]["chamfer_m"] / acc["template"]["chamfer_m"]

        def shrunk(h: dict) -> list[str]:
            labels = [k for k, r in h["perimeter_ratio"].items() if r < SHRINK_RATIO]
            return labels + (["hole-mask"] if h["hole_iou"] < CLOSING_IOU else [])

        figures["cases"][category] = {
            "stage_wall_s": round(wall, 2), "stage_cpu_s": round(cpu, 2),
            "coarse_s": metrics["coarse_seconds"], "fine_s": metrics["fine_seconds"],
            "chamfer_template_m": acc["template"]["chamfer_m"], "chamfer_coarse_m": acc["coarse"]["chamfer_m"],
            "chamfer_fine_m": acc["fine"]["chamfer_m"], "chamfer_cut": cut,
            "nc_template": acc["template"]["normal_consistency"], "nc_fine": acc["fine"]["normal_consistency"],
            "hole_on": holes_on, "hole_off": holes_off,
            "shrunk_with_hole_on": shrunk(holes_on), "shrunk_with_hole_off": shrunk(holes_off),
            "fine_mesh": metrics["fine"], **steps,
        }
        rows.append((category, wall, cpu, acc, cut, holes_on, holes_off, steps))

    print(f"{'case':<9} {'wall s':>7} {'cpu s':>7} {'CD tmpl mm':>10} {'CD coarse':>9} {'CD fine':>8} {'cut':>5} "
          f"{'NC tmpl':>7} {'NC fine':>7} {'IoU on':>6} {'IoU off':>7} {'step s':>7} {'dense s':>7}")
    for category, wall, cpu, acc, cut, on, off, steps in rows:
        print(f"{category:<9} {wall:7.1f} {cpu:7.1f} {acc['template']['chamfer_m'] * 1e3:10.2f} "
              f"{acc['coarse']['chamfer_m'] * 1e3:9.2f} {acc['fine']['chamfer_m'] * 1e3:8.2f} {cut:5.0%} "
              f"{acc['template']['normal_consistency']:7.4f} {acc['fine']['normal_consistency']:7.4f} "
              f"{on['hole_iou']:6.3f} {off['hole_iou']:7.3f} {steps['fine_step_s']:7.3f} "
              f"{steps['fine_step_dense_s']:7.3f}")
        for label in on["perimeter_ratio"]:
            print(f"  opening {label:<6} perimeter fine/coarse: hole on {on['perimeter_ratio'][label]:.3f}, "
                  f"off {off['perimeter_ratio'][label]:.3f}")
    print(json.dumps(figures, default=float))


if __name__ == "__main__":
    main()
