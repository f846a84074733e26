"""The ``texture`` stage (paper §3.4): fine mesh + Gaussian renders -> NeTF, xatlas UVs, baked texture.png.

Writes ``textured.ply`` (the mesh split along UV seams, per-vertex ``s``/``t`` with v up), its openings file
and ``texture.png``, which the export stage embeds; ``netf.pt`` (the field's weights) and ``turntable.webp``.

The texture is albedo, glTF's base colour: the views' lighting (a grey degree-4 polynomial of the normal, fitted
to the training pixels, ``pipeline.texture.lighting``) is divided out by fitting the field through it, and the
held-out scores light the texture the same way. The stage then checks its own output: where one flat colour
scores better on the held-out views than the baked texture, the flat colour goes out (``handed_on``,
``self_check``).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import torch
from PIL import Image

from pipeline.errors import InvalidInput
from pipeline.export.mesh_source import MESH_SOURCES, choose_source, load_garment
from pipeline.guidance.registry import preset_for_guidance
from pipeline.presets import TextureConfig
from pipeline.render.cameras import orbit_cameras
from pipeline.render.mesh_raster import rasterize
from pipeline.stage import StageContext, StageResult
from pipeline.texture.bake import bake_texture
from pipeline.texture.field import TextureField, save_field
from pipeline.texture.fit import PixelSamples, fit_field, render_field, surface_samples, view_weights
from pipeline.texture.lighting import LIGHT_DEGREE, Shading, fit_shading, mesh_vertex_normals, relit_srgb, shade_images
from pipeline.texture.seams import seam_report
from pipeline.texture.textured_render import render_textured, write_turntable
from pipeline.texture.normal_map import ViewNormals, bake_normal_map, held_out_normal_error_deg, vertex_tangents
from pipeline.texture.uv import UVMesh, split_openings, unwrap
from pipeline.texture.refine import refine_with_vsd, vsd_guidance_from_job
from pipeline.texture.views import Framing, ViewSet, framing_of, look_target, training_and_held_out

MESH_FILE = "textured.ply"
OPENINGS_FILE = "textured.openings.json"
TEXTURE_FILE = "texture.png"
FIELD_FILE = "netf.pt"
TURNTABLE_FILE = "turntable.webp"
NORMAL_FILE = "texture_normal.png"
CHART_PADDING_PX = 4
"""Texels xatlas leaves between charts; the 16 px dilation then fills them from both sides."""


def psnr_db(image: torch.Tensor, reference: torch.Tensor, mask: torch.Tensor) -> float:
    """PSNR over the pixels of ``mask [B, H, W]`` of images ``[B, H, W, 3]`` in [0, 1]."""
    mse = float(((image - reference)[mask.bool()] ** 2).mean()) if mask.any() else 0.0
    return float("inf") if mse == 0 else 10.0 * float(np.log10(1.0 / mse))


EDGE_PX = 2
"""Width of the band scored apart from the interior: silhouettes and occlusion edges, where the mesh's outline
and the Gaussians' disagree by a pixel or two whatever the texture holds."""
DEPTH_JUMP_M = 0.02
"""Depth step between neighbouring pixels that marks an occlusion edge (a sleeve over the torso)."""


def edge_band(verts_m: torch.Tensor, faces: torch.Tensor, cameras, both: torch.Tensor) -> torch.Tensor:
    """``[B, H, W]`` bool: pixels of ``both`` (mesh and Gaussians cover them) within ``EDGE_PX`` of its outline or
    of one of the mesh's occlusion edges."""
    from scipy import ndimage

    raster = rasterize(verts_m, faces, cameras=cameras)
    depth, covered = raster.depth.numpy(), raster.coverage.numpy() > 0
    edge = np.zeros_like(covered)
    for axis in (1, 2):
        for shift in (1, -1):
            pair = covered & np.roll(covered, shift, axis)
            edge |= pair & (np.abs(depth - np.roll(depth, shift, axis)) > DEPTH_JUMP_M)
    region = both.numpy().astype(bool)
    cross = np.zeros((1, 3, 3), bool)
    cross[0, 1, :] = cross[0, :, 1] = True
    interior = ndimage.binary_erosion(region, structure=cross, iterations=EDGE_PX, border_value=0)
    interior &= ~ndimage.binary_dilation(edge, structure=cross, iterations=EDGE_PX)
    return torch.from_numpy(region & ~interior)


DELIGHT_MODES = ("views", "mesh", "off")
"""``TextureConfig.delight``: where the shading is read (the views' normals, the mesh's), or not divided out."""


def views_shading(config: TextureConfig, samples: PixelSamples, verts: torch.Tensor, faces: torch.Tensor
                  ) -> Shading | None:
    """The lighting the training views carry (``pipeline.texture.lighting``), or None with ``delight=off``."""
    if config.delight not in DELIGHT_MODES:
        raise InvalidInput(f"texture.delight: expected one of {', '.join(DELIGHT_MODES)}, got {config.delight!r}",
                           field="texture.delight")
    if config.delight == "off":
        return None
    return fit_shading(samples.normals, samples.rgb, mesh_vertex_normals(verts, faces),
                       view_weights(samples, config.view_weight_power))


def lit_like_views(image: torch.Tensor, shade: torch.Tensor | None) -> torch.Tensor:
    """Renders of the texture ``[B, H, W, 3]`` under the views' shading ``[B, H, W]`` (as they are without one)."""
    return image if shade is None else relit_srgb(image, shade)


def choose_texture(uv_mesh: UVMesh, baked: np.ndarray, filled: np.ndarray, held_out: ViewSet,
                   shade: torch.Tensor | None, both: torch.Tensor) -> tuple[str, np.ndarray, dict[str, Any]]:
    """The stage's self-check: the baked texture against its fallback, one flat colour (the texture's mean over
    its charts), both under the views' shading on the held-out views; the better one goes out (``handed_on``)."""
    flat = np.round(baked[filled].mean(0) * 255.0) / 255.0
    candidates = {"texture": baked, "flat": np.broadcast_to(flat, baked.shape).astype(np.float32)}
    figures: dict[str, Any] = {}
    for name, image in candidates.items():
        rendered, _ = render_textured(uv_mesh, image, held_out.cameras)
        figures[name] = {"held_out_psnr_db": round(psnr_db(lit_like_views(rendered, shade), held_out.rgb, both), 3)}
    handed = "texture" if figures["texture"]["held_out_psnr_db"] >= figures["flat"]["held_out_psnr_db"] else "flat"
    return handed, candidates[handed], figures


def lighting_metrics(shading: Shading | None, samples: PixelSamples, config: TextureConfig) -> dict[str, Any]:
    """What was divided out: the mode, the shading polynomial and the spread of the shading over the training
    pixels."""
    if shading is None:
        return {"delight": "off"}
    return {"delight": config.delight, "degree": LIGHT_DEGREE,
            "coefficients": [round(c, 5) for c in shading.coefficients], **shading.spread(samples.normals)}


def untextured_sources():
    """The mesh stages' outputs, most refined first (never this stage's own textured.ply)."""
    return tuple(s for s in MESH_SOURCES if s.texture_file is None)


def write_textured_mesh(mesh: UVMesh, openings: dict[str, np.ndarray], header: dict[str, Any], workdir: Path
                        ) -> None:
    """``textured.ply`` with per-vertex UVs and ``textured.openings.json`` indexing its vertices."""
    import trimesh

    tm = trimesh.Trimesh(mesh.vertices_m, mesh.faces, process=False,
                         visual=trimesh.visual.TextureVisuals(uv=mesh.uvs))
    (workdir / MESH_FILE).write_bytes(tm.export(file_type="ply", encoding="binary"))
    records = [{"label": label, "loop": [int(i) for i in loop]} for label, loop in openings.items()]
    document = {**header, "openings": records}
    (workdir / OPENINGS_FILE).write_text(json.dumps(document, indent=2) + "\n", encoding="utf-8")


def _openings_header(path: Path) -> dict[str, Any]:
    if not path.is_file():
        return {}
    data = json.loads(path.read_text(encoding="utf-8"))
    return {k: v for k, v in data.items() if k != "openings"} if isinstance(data, dict) else {}


def turntable(mesh: UVMesh, texture: np.ndarray, framing: Framing, config: TextureConfig,
              shading: Shading | None = None) -> torch.Tensor:
    """Frames ``[N, S, S, 3]`` of the textured mesh turning once, seen from 10 deg above, lit by ``shading`` at
    the mesh's normals (the texture is albedo; unlit it would look flat) or, without one, as the texture is."""
    azim = np.arange(config.turntable_frames) * (360.0 / config.turntable_frames)
    cams = orbit_cameras(10.0, azim, framing.distance_m, framing.fov_deg, config.turntable_size_px, framing.target)
    verts = torch.as_tensor(mesh.vertices_m, dtype=torch.float32)
    faces = torch.as_tensor(mesh.faces)
    frames = []
    for start in range(0, len(cams), 6):
        part = cams[list(range(start, min(start + 6, len(cams))))]
        image = render_textured(mesh, texture, part)[0]
        shade = None if shading is None else shade_images(verts, faces, part, shading)
        frames.append(lit_like_views(image, shade))
    return torch.cat(frames)


def refine_stage(ctx: StageContext, field: TextureField, verts: torch.Tensor, faces: torch.Tensor,
                 samples, framing: Framing) -> list[dict[str, float]]:
    """VSD refinement when the job's guidance is the diffusion model (its budget for the device the model runs on);
    nothing with the embedded guide."""
    preset = preset_for_guidance(ctx.params.options, ctx.preset)
    config = preset.texture
    guidance = vsd_guidance_from_job(ctx.params.options, ctx.params.prompt, preset, ctx.params.seed)
    if guidance is None or config.vsd_iterations == 0:
        return []
    every = max(config.vsd_iterations // 10, 1)
    return refine_with_vsd(
        field, verts, faces, samples, guidance, framing, config.vsd_iterations, config.vsd_render_px,
        config.lr_hash, config.lr_mlp, config.pixels_per_step, ctx.params.seed,
        on_step=lambda s: ctx.progress(0.7 + 0.05 * s / config.vsd_iterations, "VSD refinement")
        if s % every == 0 else None)


def bake_normals(ctx: StageContext, uv_mesh: UVMesh, verts: torch.Tensor, faces: torch.Tensor, held_out: ViewSet
                 ) -> tuple[dict[str, Any], bool]:
    """texture_normal.png from views.npz's normal maps, in the frame the GLB will carry: its figures, and
    whether it was written (not when no view's normals reach the mesh: a flat map would change nothing)."""
    from pipeline.deform.guidance import read_views
    from pipeline.export.gltf import vertex_normals

    config = ctx.preset.texture
    views = read_views(ctx.workdir / "views.npz")
    source = ViewNormals(verts, faces, views.cameras, views.normals, views.mask)
    normals = vertex_normals(uv_mesh.vertices_m, uv_mesh.faces)
    tangents = vertex_tangents(uv_mesh.vertices_m, uv_mesh.faces, uv_mesh.uvs, normals)
    image, filled = bake_normal_map(source, uv_mesh, normals, tangents, config.texture_size_px, config.gutter_px)
    if source.seen_share == 0.0:
        return {"normal_seen_share": 0.0}, False
    encoded = (np.clip(image, 0, 1) * 255 + 0.5).astype(np.uint8)
    Image.fromarray(encoded).save(ctx.path(NORMAL_FILE))
    # From all three channels: z alone near 1 is too coarse in 8 bits (255 covers tilts up to 5 deg).
    local = encoded[filled].astype(np.float64) / 127.5 - 1.0
    tilt = np.degrees(np.arctan2(np.linalg.norm(local[:, :2], axis=1), local[:, 2]))
    metrics = {"normal_map_px": config.texture_size_px, "normal_tilt_deg_median": round(float(np.median(tilt)), 3),
               "normal_tilt_deg_p95": round(float(np.percentile(tilt, 95)), 3),
               "normal_seen_share": round(source.seen_share, 4)}
    if held_out.normals is not None:
        # Scored like the colours: against Gaussian renders the map never saw, where they cover the garment.
        mapped, plain = held_out_normal_error_deg(encoded.astype(np.float32) / 255.0, uv_mesh, normals, tangents,
                                                  held_out.cameras, held_out.normals, held_out.mask)
        metrics["held_out_normal_error_deg"] = round(mapped, 3)
        metrics["held_out_normal_error_mesh_only_deg"] = round(plain, 3)
    return metrics, True


def garment_uv_mesh(workdir: Path, vertices_m: np.ndarray, faces: np.ndarray, size_px: int) -> tuple[UVMesh, str]:
    """The garment's UV layout: its sewing pattern's panels when the template was sewn (``panels``), else xatlas
    charts (``xatlas``)."""
    from pipeline.texture.panel_uv import panel_unwrap, sewn_pattern_chart

    sewn = sewn_pattern_chart(workdir)
    if sewn is not None:
        return panel_unwrap(*sewn, vertices_m, faces, size_px, CHART_PADDING_PX), "panels"
    return unwrap(vertices_m, faces, size_px, CHART_PADDING_PX), "xatlas"


def teacher_texture_scores(ctx: StageContext, uv_mesh: UVMesh, baked: np.ndarray) -> dict[str, Any]:
    """The baked texture against the guidance truth's albedo (the embedded teacher), or {} where there is none."""
    from pipeline.guidance.scoring import job_truth, texture_scores

    truth = job_truth(ctx.workdir, ctx.params.seed, dict(ctx.params.options), ctx.preset)
    if truth is None:
        return {}
    return texture_scores(uv_mesh.vertices_m, uv_mesh.faces, uv_mesh.uvs, baked, truth, seed=ctx.params.seed)


def run_texture(ctx: StageContext) -> StageResult:
    """Fit the NeTF to the Gaussian renders, unwrap, bake, score and write the textured garment."""
    config = ctx.preset.texture
    seed = ctx.params.seed
    source = choose_source(ctx.workdir, untextured_sources())
    garment = load_garment(ctx.workdir, (source,))
    verts = torch.as_tensor(garment.vertices, dtype=torch.float32)
    faces = torch.as_tensor(garment.faces)
    ctx.progress(0.02, f"texturing {garment.source}")

    train, held_out = training_and_held_out(ctx.workdir, config.train_views, config.held_out_views, seed)
    from_views = config.delight == "views"
    samples = surface_samples(verts, faces, train.cameras, train.rgb, train.mask,
                              train.normals if from_views else None)
    shading = views_shading(config, samples, verts, faces)
    if shading is not None:  # the field is fitted as albedo, lit by the views' shading
        samples.shade = shading.of(samples.normals)
    ctx.progress(0.1, f"{len(samples)} garment pixels from {len(train)} views")

    field = TextureField.around(garment.vertices, config, seed)
    every = max(config.iterations // 20, 1)
    log = fit_field(field, samples, config, seed,
                    on_step=lambda s: ctx.progress(0.1 + 0.6 * s / config.iterations, "fitting the texture field")
                    if s % every == 0 else None)
    framing = framing_of(train.cameras, look_target(train.cameras))
    vsd_log = refine_stage(ctx, field, verts, faces, samples, framing)
    save_field(field, ctx.path(FIELD_FILE))

    uv_mesh, uv_layout = garment_uv_mesh(ctx.workdir, garment.vertices, garment.faces, config.texture_size_px)
    texture, filled = bake_texture(field.colours, uv_mesh, config.texture_size_px, config.gutter_px)
    baked = (np.clip(texture, 0, 1) * 255 + 0.5).astype(np.uint8).astype(np.float32) / 255.0  # what the PNG holds
    normal_metrics, normal_written = (bake_normals(ctx, uv_mesh, verts, faces, held_out) if config.normal_map
                                      else ({}, False))
    if not normal_written:  # an earlier run's map would not fit this run's UVs
        ctx.path(NORMAL_FILE).unlink(missing_ok=True)
    header = _openings_header(ctx.workdir / source.openings_file)
    write_textured_mesh(uv_mesh, split_openings(garment.openings, uv_mesh.source_vertex), header, ctx.workdir)
    ctx.progress(0.8, "texture baked")

    # Score what the exports carry: the 8-bit texture on the UV mesh, lit as the views were, against Gaussian
    # renders it never saw; then hand on the texture or, where it does worse there, one flat colour.
    held_shade = None if shading is None else shade_images(verts, faces, held_out.cameras, shading,
                                                           held_out.normals if from_views else None)
    both = (render_textured(uv_mesh, baked, held_out.cameras)[1] > 0) & (held_out.mask > 0)
    handed_on, baked, self_check = choose_texture(uv_mesh, baked, filled, held_out, held_shade, both)
    Image.fromarray((baked * 255 + 0.5).astype(np.uint8)).save(ctx.path(TEXTURE_FILE))
    rendered = lit_like_views(render_textured(uv_mesh, baked, held_out.cameras)[0], held_shade)
    with torch.no_grad():  # the field itself on the mesh: what the bake had to keep
        field_rendered = lit_like_views(render_field(field, verts, faces, held_out.cameras), held_shade)
    edge = edge_band(verts, faces, held_out.cameras, both)
    seams = seam_report(uv_mesh, baked, seed=seed)
    frames = turntable(uv_mesh, baked, framing, config, shading)
    turntable_bytes = write_turntable(ctx.path(TURNTABLE_FILE), frames)
    ctx.preview(TURNTABLE_FILE)
    ctx.progress(1.0, "texture scored")

    metrics: dict[str, Any] = {
        "source": garment.source,
        "train_views": len(train),
        "held_out_views": len(held_out),
        "train_pixels": len(samples),
        "fit_mse_first": round(log.losses[0], 6),
        "fit_mse_last": round(float(np.mean(log.losses[-10:])), 6),
        "fit_seconds_per_step": round(log.seconds_per_step, 4),
        "held_out_psnr_db": round(psnr_db(rendered, held_out.rgb, both), 3),
        "held_out_psnr_field_db": round(psnr_db(field_rendered, held_out.rgb, both), 3),
        # The same pixels split: the interior, and the band along silhouettes and occlusion edges.
        "held_out_psnr_interior_db": round(psnr_db(rendered, held_out.rgb, both & ~edge), 3),
        "held_out_psnr_edge_db": round(psnr_db(rendered, held_out.rgb, edge), 3),
        "held_out_edge_share": round(float(edge.sum()) / max(int(both.sum()), 1), 4),
        "texture_size_px": config.texture_size_px,
        "uv_layout": uv_layout,
        "charts": uv_mesh.charts,
        "uv_utilization": round(uv_mesh.utilization, 4),
        "texel_coverage": round(float(filled.mean()), 4),
        "seam_jump": round(seams.seam_jump, 5),
        "interior_jump": round(seams.interior_jump, 5),
        "seam_ratio": round(seams.ratio, 3),
        "textured_vertices": int(len(uv_mesh.vertices_m)),
        "turntable_frames": int(len(frames)),
        "turntable_bytes": int(turntable_bytes),
        "vsd_steps": len(vsd_log),
        "handed_on": handed_on,
        "kept_input": handed_on == "flat",
        "self_check": self_check,
        "lighting": lighting_metrics(shading, samples, config),
    }
    metrics.update(normal_metrics)
    teacher = teacher_texture_scores(ctx, uv_mesh, baked)
    if teacher:
        metrics["teacher"] = teacher
    if vsd_log:
        metrics["vsd_reconstruction_last"] = round(vsd_log[-1]["reconstruction"], 6)
    files = (MESH_FILE, OPENINGS_FILE, TEXTURE_FILE, FIELD_FILE, TURNTABLE_FILE) + ((NORMAL_FILE,) if normal_written
                                                                                   else ())
    return StageResult(files=files, metrics=metrics)
