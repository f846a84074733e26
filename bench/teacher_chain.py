"""The chain scored against the embedded guide's teacher, per garment kind and seed (``bench.deform --teacher``,
``bench.texture --teacher``).

Each case: the prompt of ``pipeline.pattern.design.KIND_EXAMPLES[kind]`` (or ``--prompts``), its template (sewn
from its pattern by the template stage: 15-60 s, or the garment the sewing cache kept), the embedded guide built on it, and then either the splats stage
(``--splats``: the real chain) or the teacher's own renders written as ``views.npz`` (what perfect Gaussians would
give: isolates the deformer), then the deform stage of the preset (once per ``--judges`` entry, the self-check's
views: the guide's renders of the held-out cameras or the Gaussians', on the same views) and the texture stage (the
texture once per ``--delight`` mode, or per ``--texture-variants`` entry, on the same deformed mesh, the last one's files kept). Scored: Chamfer (mm) and normal angle (deg) of template, coarse and
fine to the teacher; the texture's PSNR against the teacher's albedo in the garment's UVs (and a flat colour's);
each stage's seconds; what each stage handed on; views.npz and the template against the teacher's renders per
view (``bench.teacher_views``: mask IoU, normal angle, depth error).
"""

from __future__ import annotations

import json
import os
import tempfile
import time
from collections.abc import Mapping
from pathlib import Path

import numpy as np

TEACHER_VIEW_PX = 256
FOV_DEG = 40.0


def sewn_job(folder: Path, prompt: str, seed: int, preset: str) -> dict:
    """The parse and template stages in ``folder``; returns their seconds and the template's size."""
    from pipeline.registry import get_stage
    from pipeline.runner import run_one_stage
    from pipeline.stage import JobParams

    folder.mkdir(parents=True, exist_ok=True)
    params = JobParams(prompt=prompt, seed=seed, preset=preset)
    started = time.perf_counter()
    for stage in ("parse", "template"):
        run_one_stage(get_stage(stage), folder, params)
    seconds = time.perf_counter() - started
    metrics = json.loads((folder / "metrics.json").read_text())
    spec = json.loads((folder / "spec.json").read_text())
    return {"template_s": round(seconds, 2), "template_vertices": metrics["template"].get("vertices"),
            "details": list(spec.get("details", [])), "category": spec.get("category"),
            "template_from_cache": metrics["template"].get("sewn_from_cache")}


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


def texture_variant(text: str) -> dict:
    """``TextureConfig`` overrides from ``"name=value,name=value"`` (``"delight=off"``, ``"view_weight_power=0"``),
    each value read as its field's type."""
    import dataclasses

    from pipeline.presets import TextureConfig

    types = {f.name: type(f.default) for f in dataclasses.fields(TextureConfig)}
    overrides = {}
    for pair in filter(None, (p.strip() for p in text.split(","))):
        name, _, value = pair.partition("=")
        if name not in types:
            raise SystemExit(f"--texture-variants: unknown TextureConfig field {name!r}")
        kind = types[name]
        overrides[name] = value.lower() in ("1", "true", "yes") if kind is bool else kind(value)
    return overrides


def deform_variant(text: str) -> dict:
    """``DeformConfig`` overrides from ``"name=value,name=value"``: a DeformConfig field (``self_check_views=guide``)
    or a ``DeformLossWeights`` field, set in both stages' weights (``normal_consistency_from_start=false``)."""
    import dataclasses

    from pipeline.presets import DeformConfig, DeformLossWeights, get_preset

    config = get_preset("draft").deform
    top = {f.name: type(f.default) for f in dataclasses.fields(DeformConfig) if f.default is not dataclasses.MISSING}
    weights = {f.name: type(f.default) for f in dataclasses.fields(DeformLossWeights)}
    overrides: dict = {}
    for pair in filter(None, (p.strip() for p in text.split(","))):
        name, _, value = pair.partition("=")
        kind = top.get(name) or weights.get(name)
        if kind is None:
            raise SystemExit(f"--deform-variants: unknown DeformConfig or DeformLossWeights field {name!r}")
        parsed = value.lower() in ("1", "true", "yes") if kind is bool else kind(value)
        if name in top:
            overrides[name] = parsed
            continue
        for stage in ("coarse_weights", "fine_weights"):
            overrides[stage] = dataclasses.replace(overrides.get(stage, getattr(config, stage)), **{name: parsed})
    return overrides


def run_texture(folder: Path, params, variant: dict) -> tuple[dict, float]:
    """The texture stage with the ``TextureConfig`` overrides ``variant``: its metrics and seconds."""
    return run_stage_with(folder, params, "texture", variant)


def run_stage_with(folder: Path, params, stage: str, overrides: dict) -> tuple[dict, float]:
    """One stage on ``folder`` with its preset's config (the preset field named as the stage) changed by
    ``overrides`` for this run only: its metrics and seconds."""
    import dataclasses

    from pipeline import presets
    from pipeline.registry import get_stage
    from pipeline.runner import run_one_stage

    preset = presets.PRESETS[params.preset]
    changed = dataclasses.replace(getattr(preset, stage), **overrides)
    presets.PRESETS[params.preset] = dataclasses.replace(preset, **{stage: changed})
    try:
        started = time.perf_counter()
        result = run_one_stage(get_stage(stage), folder, params)
        return dict(result.metrics), round(time.perf_counter() - started, 2)
    finally:
        presets.PRESETS[params.preset] = preset


def texture_figures(t: dict, seconds: float) -> dict:
    """The texture stage's figures the table reports."""
    return {**t.get("teacher", {}), "held_out_psnr_db": t.get("held_out_psnr_db"), "handed_on": t.get("handed_on"),
            "self_check": t.get("self_check"), "lighting": t.get("lighting"), "texture_s": seconds}


def variant_label(variant: dict) -> str:
    return ",".join(f"{k}={v}" for k, v in variant.items()) or "preset"


def run_deform(folder: Path, params, overrides: dict) -> tuple[dict, float]:
    """The deform stage with the ``DeformConfig`` ``overrides``: its metrics and seconds."""
    return run_stage_with(folder, params, "deform", overrides)


def deform_figures(d: dict, seconds: float) -> dict:
    """The deform stage's figures the table reports."""
    return {"teacher": d.get("teacher", {}), "handed_on": d.get("handed_on"), "kept_input": d.get("kept_input"),
            "self_check_views": d.get("self_check_views"), "self_check": d.get("self_check", {}),
            "deform_s": seconds}


def run_case(kind: str, seed: int, preset: str, splats: bool, root: Path, prompt: str | None = None,
             variants: tuple[dict, ...] = ({},), deform_variants: Mapping[str, dict] | None = None) -> dict:
    """One kind (or ``prompt``) and seed through the chain; its figures. The deform stage runs once per
    ``deform_variants`` entry (label -> DeformConfig overrides; default: the preset's own, labelled ``guide``) on the
    same views, the last run's files kept for the texture stage (none when ``variants`` is empty)."""
    from pipeline.pattern.design import KIND_EXAMPLES
    from pipeline.registry import get_stage
    from pipeline.runner import run_one_stage
    from pipeline.stage import JobParams

    prompt = prompt or KIND_EXAMPLES[kind]
    folder = root / f"{kind.replace(' ', '_')}_{seed}_{abs(hash(prompt)) % 10_000}"
    row: dict = {"kind": kind, "prompt": prompt, "seed": seed, **sewn_job(folder, prompt, seed, preset)}
    params = JobParams(prompt=prompt, seed=seed, preset=preset)
    if splats:
        started = time.perf_counter()
        run_one_stage(get_stage("splats"), folder, params)
        row["splats_s"] = round(time.perf_counter() - started, 2)
    else:
        row["teacher_views_s"] = teacher_views(folder, seed, preset)
    from bench.teacher_views import measure

    row["views_vs_teacher"] = measure(folder, seed, preset)["mean"]  # before deform: the template's and the views'
    row["deform_by_judge"] = {}
    for label, overrides in (deform_variants or {"guide": {}}).items():
        d, seconds = run_deform(folder, params, overrides)
        row["deform_by_judge"][label] = deform_figures(d, seconds)
    row["deform_s"] = list(row["deform_by_judge"].values())[-1]["deform_s"]
    row["texture_by_variant"] = {}
    for variant in variants:
        t, seconds = run_texture(folder, params, variant)
        row["texture_by_variant"][variant_label(variant)] = texture_figures(t, seconds)
    metrics = json.loads((folder / "metrics.json").read_text())
    if splats:
        s = metrics["splats"]
        row["splats"] = {k: s.get(k) for k in ("heldout_psnr_db", "mask_iou", "kept_input")}
    d = metrics["deform"]
    row["teacher"] = d.get("teacher", {})
    row["deform_handed_on"] = d.get("handed_on")
    row["deform_kept_input"] = d.get("kept_input")
    row["self_check"] = d.get("self_check", {})
    row["texture"] = row["texture_by_variant"][variant_label(variants[-1])] if variants else {}
    row["texture_s"] = row["texture"].get("texture_s", 0.0)
    return row


def run_table(kinds: list[str], seeds: list[int], preset: str, splats: bool, prompts: list[str] | None = None,
              variants: tuple[dict, ...] = ({},), deform_variants: Mapping[str, dict] | None = None) -> dict:
    """Every kind x seed (``prompts[i]`` replacing kind i's example prompt); prints one line per case and texture
    mode, and returns the figures."""
    figures: dict = {"preset": preset, "views": "splats stage" if splats else "teacher renders",
                     "seeds": seeds,
                     "texture_variants": [variant_label(v) for v in variants], "load_average": list(os.getloadavg()), "cases": []}
    print(f"{'kind':<18} {'seed':>4} {'CD tmpl':>7} {'coarse':>7} {'fine':>7} {'NA tmpl':>7} {'out NA':>6} "
          f"{'judge':>9} {'out':>8} {'out CD':>7} {'texture':>7} {'tex dB':>6} {'flat dB':>7} {'tex out':>7} "
          f"{'tmpl s':>6} {'deform s':>8} {'texture s':>9}")
    with tempfile.TemporaryDirectory() as root:
        for i, kind in enumerate(kinds):
            prompt = (prompts[i] if i < len(prompts) else "") or None
            for seed in seeds:
                row = run_case(kind, seed, preset, splats, Path(root), prompt, variants, deform_variants)
                figures["cases"].append(row)
                for judge, d in row["deform_by_judge"].items():
                    t = d["teacher"]
                    for mode, x in (row["texture_by_variant"] or {"-": {}}).items():
                        print(f"{kind:<18} {seed:>4} {t['template']['chamfer_mm']:7.2f} "
                              f"{t['coarse']['chamfer_mm']:7.2f} {t.get('fine_fitted', t['fine'])['chamfer_mm']:7.2f} "
                              f"{t['template']['normal_angle_deg']:7.2f} {t['fine']['normal_angle_deg']:6.2f} "
                              f"{judge:>9} {str(d['handed_on']):>8} {t['fine']['chamfer_mm']:7.2f} {mode:>7} "
                              f"{x.get('psnr_vs_albedo_db', float('nan')):6.2f} "
                              f"{x.get('flat_colour_psnr_vs_albedo_db', float('nan')):7.2f} "
                              f"{str(x.get('handed_on')):>7} {row['template_s']:6.1f} {d['deform_s']:8.1f} "
                              f"{x.get('texture_s', 0.0):9.1f}", flush=True)
    figures["load_average_end"] = list(os.getloadavg())
    return figures


def add_arguments(parser) -> None:
    """The ``--teacher`` options shared by bench.deform and bench.texture."""
    parser.add_argument("--teacher", action="store_true", help="the chain scored against the embedded teacher, "
                        "per garment kind x seed (bench/teacher_chain.py)")
    parser.add_argument("--kinds", default="", help="with --teacher: comma-separated KINDS (default: all)")
    parser.add_argument("--teacher-seeds", default="0,1,2", help="with --teacher: job seeds")
    parser.add_argument("--splats", action="store_true", help="with --teacher: the real splats stage makes the views")
    parser.add_argument("--prompts", default="", help="with --teacher: ';'-separated prompts, one per --kinds entry "
                        "in order, in place of the kinds' example prompts (an empty one keeps the example)")
    parser.add_argument("--delight", default="views", help="with --teacher: comma-separated texture.delight modes "
                        "(views, mesh, off), each a run of the texture stage on the same deformed mesh")
    parser.add_argument("--judges", default="guide", help="with --teacher: comma-separated "
                        "DeformConfig.self_check_views values (guide, gaussians), each a run of the deform stage on "
                        "the same views (the last one's files go on to the texture stage)")
    parser.add_argument("--deform-variants", default="", help="with --teacher: ';'-separated DeformConfig or "
                        "DeformLossWeights overrides (the latter set in both stages), each a run of the deform stage "
                        "on the same views (e.g. 'normal_consistency_from_start=false;normal_consistency_from_start"
                        "=true'); replaces --judges")
    parser.add_argument("--no-texture", action="store_true", help="with --teacher: stop after the deform stage")
    parser.add_argument("--texture-variants", default="", help="with --teacher: ';'-separated TextureConfig "
                        "overrides, each a run of the texture stage on the same deformed mesh (e.g. "
                        "'view_weight_power=0;view_weight_power=8'); replaces --delight")


def main_teacher(args) -> None:
    from pipeline.pattern.design import KINDS

    kinds = [k.strip() for k in args.kinds.split(",") if k.strip()] or list(KINDS)
    if unknown := set(kinds) - set(KINDS):
        raise SystemExit(f"--kinds: unknown {sorted(unknown)}; expected some of {', '.join(KINDS)}")
    seeds = [int(s) for s in args.teacher_seeds.split(",") if s.strip()]
    prompts = [p.strip() for p in args.prompts.split(";")] if args.prompts.strip() else []  # "" keeps the kind's
    if args.texture_variants.strip():
        variants = tuple(texture_variant(v) for v in args.texture_variants.split(";"))
    else:
        variants = tuple({"delight": m.strip()} for m in args.delight.split(",") if m.strip())
    if getattr(args, "no_texture", False):
        variants = ()
    if getattr(args, "deform_variants", "").strip():
        deform_variants = {v.strip(): deform_variant(v) for v in args.deform_variants.split(";") if v.strip()}
    else:
        judges = (j.strip() for j in getattr(args, "judges", "guide").split(",") if j.strip())
        deform_variants = {judge: {"self_check_views": judge} for judge in judges}
    print(json.dumps(run_table(kinds, seeds, getattr(args, "preset", "draft"), args.splats, prompts, variants,
                               deform_variants), default=float))
