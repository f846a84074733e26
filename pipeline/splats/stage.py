"""Gaussian stage (paper §3.2): spec.json + template -> gaussians.ply (and .spz), views.npz, previews and metrics."""

from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch

from pipeline.errors import InvalidInput
from pipeline.geometry.normals import tangent_frame
from pipeline.guidance.base import Guidance, GuidanceScene
from pipeline.guidance.registry import diffusion_device, guidance_from_job
from pipeline.normals.base import NormalInputs
from pipeline.normals.registry import normals_from_job
from pipeline.parse.spec import GarmentSpec
from pipeline.presets import SplatsConfig
from pipeline.render.cameras import paper_views
from pipeline.splats.gaussians import GaussianSet, init_from_template
from pipeline.splats.init_shape import colour_structure, shape_across_edges
from pipeline.splats.optimize import Framing, TrainLog, optimise
from pipeline.splats.views import mask_iou, psnr_db, render_views, write_grid_png, write_views_npz
from pipeline.stage import StageContext, StageResult

PLY_NAME = "gaussians.ply"
SPZ_NAME = "gaussians.spz"
VIEWS_NAME = "views.npz"
PREVIEW_RGB = "splats_preview.png"
PREVIEW_NORMALS = "splats_normals.png"


def read_openings(path: Path) -> dict[str, np.ndarray]:
    """Opening label -> vertex loop from template.openings.json (empty when the file is absent)."""
    if not path.is_file():
        return {}
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
        return {o["label"]: np.asarray(o["loop"], dtype=np.int64) for o in doc["openings"]}
    except (ValueError, KeyError, TypeError) as exc:
        raise InvalidInput(f"template.openings.json: expected {{'openings': [{{label, loop}}]}} ({exc})",
                           field="template.openings.json") from None


def load_scene(workdir: Path, seed: int) -> GuidanceScene:
    """The spec and template this stage starts from."""
    from pipeline.template.io import read_template_ply

    spec = GarmentSpec.from_json((workdir / "spec.json").read_text(encoding="utf-8"))
    vertices, faces = read_template_ply(workdir / "template.ply")
    if len(faces) == 0:
        raise InvalidInput("template.ply: expected a triangle mesh, got no faces", field="template.ply")
    from pipeline.geometry.panel_chart import load_panel_chart
    from pipeline.template.sewn import PANELS_NAME

    return GuidanceScene(spec=spec, vertices_m=vertices, faces=faces,
                         openings=read_openings(workdir / "template.openings.json"), seed=seed, workdir=workdir,
                         print_chart=load_panel_chart(workdir / PANELS_NAME, vertices, faces))


def initial_gaussians(scene: GuidanceScene, guidance: Guidance, config: SplatsConfig, seed: int) -> GaussianSet:
    """Gaussians on the template, coloured by the guide where it can say (else grey), and, where it can, narrowed
    across its colour edges (``init_shape``)."""
    gaussians, points, normals, spacing_m = init_from_template(
        scene.vertices_m, scene.faces, config.init_points, config.init_jitter_m, seed)
    # Colour at (nearly) the Gaussian's own point: averaging over its whole footprint blurred print edges twice,
    # once here and once more by the Gaussian's own extent.
    footprint_m = config.init_colour_footprint * spacing_m
    colours = guidance.surface_rgb(points, normals, footprint_m=footprint_m)
    if colours is None:
        return gaussians
    gaussians.colors = torch.tensor(np.clip(colours, 0, 1), dtype=torch.float32)
    if config.init_edge_aspect > 1.0:
        stencil_normals = np.tile(normals, (4, 1))
        structure = colour_structure(lambda p: guidance.surface_rgb(p, stencil_normals, footprint_m=footprint_m),
                                     points, tangent_frame(normals), 0.5 * spacing_m)
        shape_across_edges(gaussians, normals, spacing_m, structure, config.init_edge_aspect)
    return gaussians


def score_views(
    guidance: Guidance, cameras, rendered: dict[str, torch.Tensor], threshold: float, every_nth: int
) -> dict[str, Any]:
    """Held-out agreement with the guide's own views (every n-th output view), where the guide can render them."""
    picked = list(range(0, len(cameras), max(every_nth, 1)))
    reference = guidance.reference_views(cameras[picked])
    if reference is None:
        return {}
    psnrs = [psnr_db(rendered["rgb"][i], reference.rgb[j]) for j, i in enumerate(picked)]
    ious = [mask_iou(rendered["alpha"][i] >= threshold, reference.alpha[j] >= 0.5) for j, i in enumerate(picked)]
    return {"heldout_psnr_db": round(float(np.mean(psnrs)), 3), "heldout_psnr_min_db": round(float(np.min(psnrs)), 3),
            "mask_iou": round(float(np.mean(ious)), 4), "mask_iou_min": round(float(np.min(ious)), 4)}


def kept_initial(
    guidance: Guidance, cameras, initial: GaussianSet, final_scores: dict[str, Any], threshold: float, every_nth: int
) -> dict[str, Any]:
    """"No stage makes it worse": the fitted Gaussians' held-out figures against the Gaussians they started as (on
    the template, coloured by the guide), on the same reference views. ``kept_input`` is true when the fit lowered
    the held-out PSNR; both sets of figures are returned. Nothing when the guide has no reference views."""
    if not final_scores:
        return {}
    picked = list(range(0, len(cameras), max(every_nth, 1)))
    start = render_views(initial, cameras[picked], guidance.background_rgb)
    padded = {key: torch.zeros((len(cameras),) + value.shape[1:], dtype=value.dtype) for key, value in start.items()}
    for key, value in start.items():
        padded[key][picked] = value
    initial_scores = score_views(guidance, cameras, padded, threshold, every_nth)
    return {"kept_input": initial_scores["heldout_psnr_db"] > final_scores["heldout_psnr_db"],
            "self_check": {"initial": initial_scores, "fitted": final_scores}}


def write_splat_files(ply_path: Path, spz_path: Path, gaussians: GaussianSet) -> None:
    """gaussians.ply in the standard 3DGS layout (SH degree 0) and the same Gaussians as a compressed .spz
    (a fifth of the size: what the web viewer loads), through the renderer's writers."""
    from pipeline.render.gaussian_project import rgb_to_sh_dc
    from pipeline.render.splat_ply import SplatCloud, write_splat_ply
    from pipeline.render.spz import write_spz

    g = gaussians.detached()
    cloud = SplatCloud(means=g.means, quats=g.quats, scales=g.scales, opacities=g.opacities,
                       sh=rgb_to_sh_dc(g.colors)[:, None, :])
    write_splat_ply(ply_path, cloud)
    write_spz(spz_path, cloud)


def _gaussian_set(cloud) -> GaussianSet:
    """A SplatCloud (activated values, SH band 0) as the GaussianSet the view renderer takes."""
    from pipeline.render.gaussian_project import SH_C0

    opacity = cloud.opacities.clamp(1e-6, 1 - 1e-6)
    return GaussianSet(means=cloud.means, log_scales=cloud.scales.log(), quats=cloud.quats,
                       opacity_logits=torch.log(opacity / (1 - opacity)),
                       colors=(0.5 + SH_C0 * cloud.sh[:, 0]).clamp(0, 1))


def write_given(ctx: StageContext, scene: GuidanceScene, guidance: Guidance, estimator, cloud) -> StageResult:
    """The guidance's own Gaussians (a capture) as the stage's output: written as they are and rendered as the 24
    views, framed on them and the template together so that the deformer sees both whole."""
    from pipeline.render.splat_ply import write_splat_ply
    from pipeline.render.spz import write_spz

    config = ctx.preset.splats
    started = time.perf_counter()
    framing = Framing.of(np.concatenate([np.asarray(scene.vertices_m), cloud.means.double().numpy()]),
                         config.fov_deg)
    cameras = paper_views(framing.distance_m, config.fov_deg, config.output_size_px, target=framing.center_m)
    ctx.progress(0.5, "rendering the 24 views of the capture")
    rendered = render_views(_gaussian_set(cloud), cameras, guidance.background_rgb,
                            rasterize_mode=guidance.rasterize_mode)
    normals = estimator.estimate(NormalInputs(cameras, rendered["rgb"], rendered["alpha"], rendered["normal"]))
    render_s = time.perf_counter() - started
    write_views_npz(ctx.path(VIEWS_NAME), cameras, rendered["rgb"], rendered["alpha"], config.mask_threshold, normals)
    write_splat_ply(ctx.path(PLY_NAME), cloud)
    write_spz(ctx.path(SPZ_NAME), cloud)
    write_grid_png(ctx.path(PREVIEW_RGB), rendered["rgb"][8:16].numpy(), columns=4)
    ctx.preview(PREVIEW_RGB)
    write_grid_png(ctx.path(PREVIEW_NORMALS), (normals[8:16].numpy() * 0.5 + 0.5), columns=4)
    ctx.preview(PREVIEW_NORMALS)
    ctx.progress(1.0, "done")
    metrics = {"guidance": guidance.metrics(), "fitted": False, "gaussians_final": len(cloud),
               "render_seconds": round(render_s, 3), "views": len(cameras), "view_size_px": config.output_size_px,
               "mask_threshold": config.mask_threshold,
               "mask_coverage": round(float((rendered["alpha"] >= config.mask_threshold).float().mean()), 4)}
    return StageResult(files=(PLY_NAME, SPZ_NAME, VIEWS_NAME, PREVIEW_RGB, PREVIEW_NORMALS), metrics=metrics)


def run_splats(ctx: StageContext) -> StageResult:
    """Grow the Gaussians under the job's guidance and write the 24 guidance views (or, where the guidance
    supplies Gaussians of its own, a capture, write and render those)."""
    # The diffusion guidance runs its own budget (the paper's on a GPU, a reduced one on the CPU), not the embedded
    # guide's schedule.
    device = diffusion_device(ctx.params.options)
    preset = ctx.preset if device is None else ctx.preset.for_diffusion(device)
    config = preset.splats
    seed = ctx.params.seed
    torch.manual_seed(seed)
    scene = load_scene(ctx.workdir, seed)
    ctx.progress(0.01, "preparing guidance")
    guidance = guidance_from_job(ctx.params.options, scene, preset)
    estimator = normals_from_job(ctx.params.options)
    given = guidance.given_gaussians()
    if given is not None:
        return write_given(ctx, scene, guidance, estimator, given)
    framing = Framing.of(np.asarray(scene.vertices_m), config.fov_deg)
    gaussians = initial_gaussians(scene, guidance, config, seed)
    n_init = len(gaussians)
    initial = gaussians.detached()
    log: TrainLog = optimise(gaussians, guidance, config, framing, seed,
                             progress=lambda f, m: ctx.progress(0.05 + 0.85 * f, m))
    ctx.progress(0.92, "rendering the 24 views")
    cameras = paper_views(framing.distance_m, config.fov_deg, config.output_size_px, target=framing.center_m)
    rendered = render_views(gaussians, cameras, guidance.background_rgb)
    scores = score_views(guidance, cameras, rendered, config.mask_threshold, config.score_every_nth_view)
    check = kept_initial(guidance, cameras, initial, scores, config.mask_threshold, config.score_every_nth_view)
    if check.get("kept_input"):  # the fit did worse than its start on the views it is judged on: keep the start
        gaussians = initial
        rendered = render_views(gaussians, cameras, guidance.background_rgb)
        scores = check["self_check"]["initial"]
    normals = estimator.estimate(NormalInputs(cameras, rendered["rgb"], rendered["alpha"], rendered["normal"]))
    write_views_npz(ctx.path(VIEWS_NAME), cameras, rendered["rgb"], rendered["alpha"], config.mask_threshold, normals,
                    rendered.get("depth"))
    write_splat_files(ctx.path(PLY_NAME), ctx.path(SPZ_NAME), gaussians)
    write_grid_png(ctx.path(PREVIEW_RGB), rendered["rgb"][8:16].numpy(), columns=4)
    ctx.preview(PREVIEW_RGB)
    write_grid_png(ctx.path(PREVIEW_NORMALS), (normals[8:16].numpy() * 0.5 + 0.5), columns=4)
    ctx.preview(PREVIEW_NORMALS)
    metrics = {
        "guidance": guidance.metrics(),
        **({"diffusion_budget": {"device": device, **dataclasses.asdict(ctx.preset.diffusion_budget(device))}}
           if device is not None else {}),
        "gaussians_initial": n_init,
        "gaussians_final": len(gaussians),
        "iterations": log.steps,
        "seconds_per_iteration": round(log.seconds_per_step, 4),
        "optimise_seconds": round(log.seconds, 3),
        "cpu_seconds_per_iteration": round(log.cpu_seconds_per_step, 4),
        "optimise_cpu_seconds": round(log.cpu_seconds, 3),
        "final_loss_terms": {k: round(v, 6) for k, v in log.final_terms.items()},
        "density_rounds": log.density_rounds,
        "views": len(cameras),
        "view_size_px": config.output_size_px,
        "mask_threshold": config.mask_threshold,
        **scores,
        **check,
    }
    ctx.progress(1.0, "done")
    return StageResult(files=(PLY_NAME, SPZ_NAME, VIEWS_NAME, PREVIEW_RGB, PREVIEW_NORMALS), metrics=metrics)
