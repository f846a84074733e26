"""Scoring a stage against its guidance's truth (the embedded teacher), for metrics.json and the benchmarks.

A stage rebuilds the job's guidance from the artifacts the splats stage started from (``spec.json``,
``template.ply``, its openings, the job's seed and options) and asks it for ``truth()``; the embedded guide is
deterministic in those, so this is the very teacher the views were rendered from. Only this module and the
benchmarks call ``truth()``: the optimisers see views alone. Any other guidance (diffusion, capture) has no truth
here and the figures are left out.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from pipeline.guidance.base import Guidance, GuidanceTruth
from pipeline.guidance.plugins import options_under

SCORED_GUIDANCE = ("embedded",)
"""Guidance plug-ins whose truth the stages score against (rebuilding one costs under a second on 2 cores)."""


def job_guidance(workdir: Path, seed: int, job_options: Mapping[str, Any], preset: Any) -> Guidance | None:
    """The job's guidance rebuilt from the splats stage's inputs, where it is one of ``SCORED_GUIDANCE`` (cheap
    and deterministic in them) and those inputs are still there; else None."""
    from pipeline.guidance.registry import DEFAULT_GUIDANCE, guidance_from_job

    name, _ = options_under(job_options, "guidance")
    if (name or DEFAULT_GUIDANCE) not in SCORED_GUIDANCE:
        return None
    if not (workdir / "spec.json").is_file() or not (workdir / "template.ply").is_file():
        return None
    from pipeline.splats.stage import load_scene

    return guidance_from_job(job_options, load_scene(workdir, seed), preset)


def job_truth(workdir: Path, seed: int, job_options: Mapping[str, Any], preset: Any) -> GuidanceTruth | None:
    """The truth behind the job's guidance views, or None where the guidance has none (or its inputs are gone)."""
    guidance = job_guidance(workdir, seed, job_options, preset)
    return None if guidance is None else guidance.truth()


def mesh_scores(verts_m: np.ndarray, faces: np.ndarray, truth: GuidanceTruth, count: int = 20000) -> dict[str, float]:
    """Chamfer (mm, both directions) and mean normal angle (deg) of a mesh to the truth surface."""
    from pipeline.deform.metrics import distance_to_truth

    return distance_to_truth(verts_m, faces, truth.vertices_m, truth.faces, count)


def albedo_psnr_db(points_m: np.ndarray, srgb: np.ndarray, truth: GuidanceTruth) -> float | None:
    """PSNR (dB) of colours ``[N, 3]`` at surface points ``[N, 3]`` against the truth's albedo there, or None when
    the truth has no albedo."""
    reference = truth.albedo_srgb(points_m)
    if reference is None:
        return None
    mse = float(np.mean((np.asarray(srgb, np.float64) - reference) ** 2))
    return float("inf") if mse == 0 else 10.0 * float(np.log10(1.0 / mse))


def texture_scores(vertices_m: np.ndarray, faces: np.ndarray, uvs: np.ndarray, texture: np.ndarray,
                   truth: GuidanceTruth, count: int = 40000, seed: int = 0) -> dict[str, float]:
    """The baked texture in the garment's own UVs against the truth's albedo: area-sampled surface points, each
    with its texel (bilinear) and the albedo the truth has there. ``psnr_vs_albedo_db``; also the PSNR of one flat
    colour (the texture's mean) against the same albedo, the figure a texture must beat to carry anything."""
    import torch
    import trimesh

    from pipeline.texture.bake import sample_texture

    mesh = trimesh.Trimesh(vertices_m, faces, process=False)
    points, face_index = trimesh.sample.sample_surface(mesh, count, seed=seed)
    tri = np.asarray(vertices_m)[np.asarray(faces)[face_index]]
    bary = trimesh.triangles.points_to_barycentric(tri, points)
    uv = np.einsum("nk,nkc->nc", bary, np.asarray(uvs)[np.asarray(faces)[face_index]])
    texels = sample_texture(torch.as_tensor(texture, dtype=torch.float32),
                            torch.as_tensor(uv, dtype=torch.float32)).double().numpy()
    psnr = albedo_psnr_db(points, texels, truth)
    if psnr is None:
        return {}
    flat = albedo_psnr_db(points, np.broadcast_to(texels.mean(0), texels.shape), truth)
    return {"psnr_vs_albedo_db": round(psnr, 3), "flat_colour_psnr_vs_albedo_db": round(float(flat), 3),
            "samples": int(count)}
