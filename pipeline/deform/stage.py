"""The deform stage: template + guidance views -> coarse.ply, fine.ply (+ their openings and normal previews)."""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Any

import numpy as np
import torch

from pipeline.deform.body_clearance import clear_of_body, made_for_body
from pipeline.deform.coarse import run_coarse_untangled
from pipeline.deform.early_stop import HeldOutCheckpoints
from pipeline.presets import DeformConfig, DeformLossWeights
from pipeline.deform.fine import run_fine
from pipeline.deform.frame import UnitFrame
from pipeline.deform.guidance import Guidance, read_views, resize_guidance
from pipeline.deform.io import read_garment, read_openings_header, write_garment, write_normal_preview
from pipeline.deform.mesh_state import DeformMesh
from pipeline.deform.metrics import loop_perimeter
from pipeline.deform.quality import ensure_min_angle, mesh_report
from pipeline.deform.self_check import improves, split_views, view_agreement
from pipeline.deform.smooth import taubin_smooth
from pipeline.errors import InvalidInput
from pipeline.stage import StageContext, StageResult

LOSS_NAMES = ("mask", "normal_consistency", "laplacian", "shading", "normal", "hole")
OFF_OPTION = "deform.off"
"""Job option naming losses to switch off in both stages, comma-separated (ablations), e.g. ``hole,shading``."""


def losses_switched_off(options: dict[str, Any]) -> tuple[str, ...]:
    """The loss names in the ``deform.off`` option; an unknown name is refused, naming the option."""
    raw = options.get(OFF_OPTION, "")
    names = [n.strip() for n in (raw.split(",") if isinstance(raw, str) else list(raw)) if n and n.strip()]
    unknown = sorted(set(names) - set(LOSS_NAMES))
    if unknown:
        raise InvalidInput(
            f"{OFF_OPTION}: unknown loss {', '.join(unknown)}; expected names from {', '.join(LOSS_NAMES)}",
            field=f"options.{OFF_OPTION}",
        )
    return tuple(names)


def without_losses(config: DeformConfig, names: tuple[str, ...]) -> DeformConfig:
    """``config`` with the named losses' weights set to 0 in both stages."""
    zero = {name: 0.0 for name in names}

    def strip(weights: DeformLossWeights) -> DeformLossWeights:
        return replace(weights, **zero)

    return replace(config, coarse_weights=strip(config.coarse_weights), fine_weights=strip(config.fine_weights))


def deform_config(ctx: StageContext) -> DeformConfig:
    """The preset's deformer config with the job's ablation switches applied."""
    base = ctx.preset.deform
    return without_losses(base, losses_switched_off(dict(ctx.params.options)))


def _perimeters(verts_m: np.ndarray, openings: dict[str, np.ndarray]) -> dict[str, float]:
    return {label: round(loop_perimeter(verts_m, loop), 5) for label, loop in openings.items()}


def input_figures(template_m, template_f, coarse_m, coarse_f, held_out: Guidance,
                  crosses: dict[str, bool]) -> dict[str, Any]:
    """Held-out figures of the template and the coarse mesh (pipeline.deform.self_check), with ``crosses`` (name ->
    whether that mesh passes through the body or itself), and ``handed_on``: the coarse mesh if it beats the
    template, else the template; nothing when no view was held out."""
    if len(held_out) == 0:
        return {}
    figures = {"template": {**view_agreement(template_m, template_f, held_out), "crosses": crosses["template"]},
               "coarse": {**view_agreement(coarse_m, coarse_f, held_out), "crosses": crosses["coarse"]}}
    return {"handed_on": "coarse" if improves(figures["coarse"], figures["template"]) else "template",
            "self_check": figures}


def self_check(before: dict[str, Any], fine_m, fine_f, held_out: Guidance, fine_crosses: bool) -> dict[str, Any]:
    """``before`` (``input_figures``) with the fine mesh judged too: kept only if it beats what it would replace.
    Returns ``handed_on`` (``template``, ``coarse`` or ``fine``), ``kept_input`` (the template handed on) and every
    mesh's figures; nothing when no view was held out."""
    if not before:
        return {}
    figures = {**before["self_check"], "fine": {**view_agreement(fine_m, fine_f, held_out), "crosses": fine_crosses}}
    handed = before["handed_on"]
    if improves(figures["fine"], figures[handed]):
        handed = "fine"
    return {"handed_on": handed, "kept_input": handed == "template", "self_check": figures}


def teacher_scores(ctx: StageContext, meshes: dict[str, tuple[np.ndarray, np.ndarray]]) -> dict[str, Any]:
    """Chamfer (mm) and normal angle (deg) of each mesh to the guidance's truth (the embedded teacher), or {}
    where the guidance has none. Scoring only: nothing here reaches the fit."""
    from pipeline.guidance.scoring import job_truth, mesh_scores

    truth = job_truth(ctx.workdir, ctx.params.seed, dict(ctx.params.options), ctx.preset)
    if truth is None:
        return {}
    return {name: mesh_scores(v, f, truth) for name, (v, f) in meshes.items()}


SELF_CHECK_VIEWS = ("guide", "gaussians")


def judging_views(ctx: StageContext, held_out: Guidance, source: str) -> tuple[Guidance, str]:
    """The held-out views the self-check judges on, and what made them.

    ``source`` ``guide``: the job's guidance's own renders of the held-out cameras where it can make them
    (``reference_views``: the embedded guide's teacher renders, what the splats stage's self-check scores against),
    else the Gaussians' (views.npz). The Gaussians start on the template and move a fraction of the relief in a
    draft's steps, so their depth leans to the template: measured on the real chain (pleated skirt, shirt) they
    ranked the template nearer than a coarse mesh that was 10-14% nearer the teacher, and the stage handed the
    template on every time. The deformer never sees these views; only the choice of what to hand on does.
    """
    if source not in SELF_CHECK_VIEWS:
        raise InvalidInput(f"deform.self_check_views: expected one of {', '.join(SELF_CHECK_VIEWS)}, got {source!r}",
                           field="deform.self_check_views")
    if source == "gaussians" or len(held_out) == 0:
        return held_out, "gaussians"
    from pipeline.guidance.scoring import job_guidance

    guide = job_guidance(ctx.workdir, ctx.params.seed, dict(ctx.params.options), ctx.preset)
    reference = None if guide is None else guide.reference_views(held_out.cameras)
    if reference is None:
        return held_out, "gaussians"
    alpha = reference.alpha.float()
    normals = reference.normals.float()
    length = normals.norm(dim=-1, keepdim=True)
    normals = torch.where(length > 1e-6, normals / length.clamp_min(1e-6), torch.zeros_like(normals))
    depth = None if reference.depth is None else reference.depth.float()
    return Guidance(held_out.cameras, reference.rgb.float(), alpha, normals, depth), "guide"


def output_smoothing(verts_unit: np.ndarray, faces: np.ndarray, config: DeformConfig) -> np.ndarray:
    """The fine mesh's Taubin passes before it is written (``DeformConfig.output_taubin_iterations``)."""
    return taubin_smooth(verts_unit, faces, config.output_taubin_iterations, config.taubin_lambda, config.taubin_mu)


CLEARANCE_ROUNDS = 3
"""Lift-then-repair rounds: the lift can leave slivers, and the angle repair can move a vertex back near the body."""


def cleared_of_body(body, mesh: DeformMesh, frame: UnitFrame, min_angle_deg: float) -> tuple[DeformMesh, dict]:
    """``mesh`` lifted off the body it was made for and repaired to the angle bound, in turns until both hold or
    the mesh is found crossing itself (``crosses_itself``: no lift off the body untangles that, and the self-check
    then refuses it; a tangled mesh took two more rounds of 3-5 s each for nothing)."""
    from pipeline.cloth.contact_check import cloth_crosses
    from pipeline.geometry.intersections import self_intersection_count
    from pipeline.geometry.quality import min_angle_deg as smallest_angle_deg

    first = None
    tangled = False
    for _ in range(CLEARANCE_ROUNDS):
        lifted_m, report = clear_of_body(body, frame.to_world(mesh.verts), mesh.faces)
        first = first or report
        mesh = ensure_min_angle(mesh.with_verts(frame.to_unit(lifted_m)), min_angle_deg)
        world = frame.to_world(mesh.verts)
        crosses = cloth_crosses(world, mesh.faces, body.vertices, body.faces)
        if not crosses and smallest_angle_deg(world, mesh.faces) >= min_angle_deg:
            break
        tangled = crosses and self_intersection_count(world, mesh.faces) > 0
        if tangled:
            break
    return mesh, {**first, "crosses_body": bool(crosses), "crosses_itself": bool(tangled)}


def finished_fine(fine: DeformMesh, coarse: DeformMesh, checkpoints: HeldOutCheckpoints | None, body,
                  frame: UnitFrame, config: DeformConfig) -> tuple[DeformMesh, dict]:
    """The fine stage's mesh as it is written: smoothed, repaired to the angle bound and cleared of the body, with
    the clearance report; ``coarse`` as it stands (already cleared) where no checkpoint beat what it would replace."""
    if checkpoints is not None and checkpoints.best_step == 0:
        return coarse, {"skipped": "the fine stage handed on its input"}
    fine = ensure_min_angle(fine.with_verts(output_smoothing(fine.verts, fine.faces, config)), config.min_angle_deg)
    return cleared_of_body(body, fine, frame, config.min_angle_deg)


def run_deform(ctx: StageContext) -> StageResult:
    """Coarse then fine deformation of ``template.ply`` against ``views.npz``; see the module doc for outputs."""
    config = deform_config(ctx)
    verts_m, faces, openings = read_garment(ctx.path("template.ply"), ctx.path("template.openings.json"))
    header = read_openings_header(ctx.path("template.openings.json"))
    all_views = resize_guidance(read_views(ctx.path("views.npz")), config.render_size_px)
    train_index, held_index = split_views(len(all_views))
    guidance = all_views.select(train_index)  # the held-out views judge the output (self_check)
    # before the seeds are set: what the judge renders must not shift the fit's random stream
    judge, judged_by = judging_views(ctx, all_views.select(held_index), config.self_check_views)
    frame = UnitFrame.fit(verts_m)
    generator = torch.Generator().manual_seed(ctx.params.seed)
    torch.manual_seed(ctx.params.seed)
    template = DeformMesh(frame.to_unit(verts_m), faces, openings)
    ctx.progress(0.0, "coarse")

    started = time.perf_counter()
    coarse, coarse_log, coarse_tangles = run_coarse_untangled(template, frame, guidance, config, generator,
                                                              lambda p: ctx.progress(0.5 * p))
    coarse_s = time.perf_counter() - started
    body = made_for_body(ctx.workdir)
    coarse, coarse_clearance = cleared_of_body(body, coarse, frame, config.min_angle_deg)
    coarse_m = frame.to_world(coarse.verts)
    write_garment(
        coarse_m, coarse.faces, coarse.openings, ctx.path("coarse.ply"), ctx.path("coarse.openings.json"), header
    )
    write_normal_preview(coarse_m, coarse.faces, ctx.path("coarse_normals.png"))
    ctx.preview("coarse_normals.png")

    from pipeline.cloth.contact_check import cloth_crosses  # ipctk loads only where a stage runs

    crosses = {"template": cloth_crosses(verts_m, faces, body.vertices, body.faces),
               "coarse": coarse_clearance["crosses_body"]}
    before = input_figures(verts_m, faces, coarse_m, coarse.faces, judge, crosses)
    checkpoints = (HeldOutCheckpoints(judge, frame, coarse.faces, config.fine_patience,
                                      before["self_check"][before["handed_on"]],
                                      lambda v: output_smoothing(v, coarse.faces, config)) if before else None)
    started = time.perf_counter()
    fine, fine_log = run_fine(coarse, frame, guidance, config, generator, lambda p: ctx.progress(0.5 + 0.45 * p),
                              checkpoints=checkpoints)
    fine, fine_clearance = finished_fine(fine, coarse, checkpoints, body, frame, config)
    fine_s = time.perf_counter() - started
    fine_m = frame.to_world(fine.verts)
    check = self_check(before, fine_m, fine.faces, judge, fine_clearance.get("crosses_body", crosses["coarse"]))
    fitted = (fine_m, fine.faces)
    # A sub-stage that made the garment worse on views it did not see hands on its input instead.
    if check.get("handed_on") == "template":
        fine, fine_m = DeformMesh(frame.to_unit(verts_m), faces, openings), verts_m
    elif check.get("handed_on") == "coarse":
        fine, fine_m = coarse, coarse_m
    write_garment(fine_m, fine.faces, fine.openings, ctx.path("fine.ply"), ctx.path("fine.openings.json"), header)
    write_normal_preview(fine_m, fine.faces, ctx.path("fine_normals.png"))
    ctx.preview("fine_normals.png")
    ctx.progress(1.0, "fine")

    metrics = {
        "losses_off": sorted(losses_switched_off(dict(ctx.params.options))),
        "coarse_seconds": round(coarse_s, 3),
        "fine_seconds": round(fine_s, 3),
        "coarse_tangles": coarse_tangles,
        "coarse_final_losses": {k: round(v, 6) for k, v in coarse_log[-1].items()} if coarse_log else {},
        "fine_final_losses": {k: round(v, 6) for k, v in fine_log[-1].items()} if fine_log else {},
        "fine_steps": checkpoints.report(len(fine_log)) if checkpoints is not None else {"steps_run": len(fine_log)},
        "opening_perimeter_m": {
            "template": _perimeters(verts_m, openings),
            "coarse": _perimeters(coarse_m, coarse.openings),
            "fine": _perimeters(fine_m, fine.openings),
        },
        "coarse": mesh_report(coarse_m, coarse.faces),
        "fine": mesh_report(fine_m, fine.faces),
        "held_out_views": int(len(held_index)),
        "self_check_views": judged_by,
        "body_clearance": {"coarse": coarse_clearance, "fine": fine_clearance},
        **check,
    }
    teacher = teacher_scores(ctx, {"template": (verts_m, faces), "coarse": (coarse_m, coarse.faces),
                                   "fine": (fine_m, fine.faces),
                                   **({"fine_fitted": fitted} if check.get("handed_on", "fine") != "fine" else {})})
    if teacher:
        metrics["teacher"] = teacher
    files = (
        "coarse.ply", "coarse.openings.json", "coarse_normals.png",
        "fine.ply", "fine.openings.json", "fine_normals.png",
    )
    return StageResult(files=files, metrics=metrics)
