"""Coarse stage (paper §3.3.1): fit the template's contour to the guidance masks, kept smooth by the regularisers."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import torch

from pipeline.presets import DeformConfig, DeformLossWeights
from pipeline.deform.frame import UnitFrame
from pipeline.deform.guidance import Guidance
from pipeline.deform.losses import mask_loss
from pipeline.deform.mesh_state import DeformMesh
from pipeline.deform.optimise import VertexOffsets
from pipeline.deform.regularizers import laplacian_loss, normal_consistency_loss
from pipeline.deform.render_ops import render_geometry

ProgressFn = Callable[[float], None]


def regulariser_loss(
    params: VertexOffsets, mesh: DeformMesh, weights: DeformLossWeights, displacement: torch.Tensor | None = None
) -> dict[str, torch.Tensor]:
    """Weighted normal-consistency and Laplacian terms (zero-weight terms skipped).

    ``displacement``: ``params.displacement()`` if the caller has it already (it costs a solve when smoothed).

    The Laplacian acts on the offsets from the stage's starting mesh, not on positions (the reference's form):
    the template's own curvature and irregular valences then exert no pull, so a high weight smooths the
    deformation without shrinking the garment or its openings.
    """
    terms: dict[str, torch.Tensor] = {}
    displacement = params.displacement() if displacement is None else displacement
    if weights.normal_consistency:
        terms["normal_consistency"] = weights.normal_consistency * normal_consistency_loss(
            params.base + displacement, mesh.topology, params.base if weights.normal_consistency_from_start else None
        )
    if weights.laplacian:
        terms["laplacian"] = weights.laplacian * laplacian_loss(displacement, mesh.laplacian)
    return terms


def scaled_after_remesh(weights: DeformLossWeights, factor: float) -> DeformLossWeights:
    """The reference's reweighting after a remesh: smoother regularisers on the finer mesh."""
    return replace(
        weights, normal_consistency=weights.normal_consistency * factor, laplacian=weights.laplacian * factor
    )


def run_coarse(
    mesh: DeformMesh,
    frame: UnitFrame,
    guidance: Guidance,
    config: DeformConfig,
    generator: torch.Generator,
    progress: ProgressFn = lambda _: None,
) -> tuple[DeformMesh, list[dict[str, float]]]:
    """Mask + normal consistency + Laplacian, Adam on vertex offsets, one opening-keeping remesh part-way.

    Returns the coarse mesh and a per-step loss log.
    """
    weights = config.coarse_weights
    lr = config.coarse_lr
    params = VertexOffsets(mesh, lr)
    remesh_step = int(config.remesh_at_fraction * config.coarse_iterations) if config.remesh_edge_factor else -1
    history: list[dict[str, float]] = []
    for step in range(config.coarse_iterations):
        if step == remesh_step and step > 0:
            mesh = mesh.with_verts(params.current_verts()).remeshed(
                config.remesh_edge_factor, config.remesh_max_vertices
            )
            weights = scaled_after_remesh(weights, config.remesh_regulariser_factor)
            lr *= config.remesh_lr_factor
            params = VertexOffsets(mesh, lr)
        views = torch.randperm(len(guidance), generator=generator)[: config.coarse_views_per_step]
        batch = guidance.select(views)
        verts_unit = params.positions()
        terms = regulariser_loss(params, mesh, weights)
        if weights.mask:
            verts_world = frame.to_world_torch(verts_unit)
            render = render_geometry(verts_world, mesh.faces_torch, batch.cameras, False, mesh.edges)
            terms["mask"] = weights.mask * mask_loss(render.mask, batch.mask)
        total = sum(terms.values())
        total.backward()
        params.step()
        history.append({name: float(value.detach()) for name, value in terms.items()})
        progress((step + 1) / config.coarse_iterations)
    return mesh.with_verts(params.current_verts()), history


def run_coarse_untangled(
    mesh: DeformMesh,
    frame: UnitFrame,
    guidance: Guidance,
    config: DeformConfig,
    generator: torch.Generator,
    progress: ProgressFn = lambda _: None,
) -> tuple[DeformMesh, list[dict[str, float]], dict[str, int | float]]:
    """``run_coarse``, fitted once more from ``mesh`` with the Laplacian weight x ``coarse_tangle_laplacian_factor``
    when its result crosses itself more than ``mesh`` does; the result with fewer crossings is kept.

    Layered panels (a pocket sewn on a leg, 2-3 mm apart) are what the mask loss pulls through each other: on the
    real chain's cargo trousers (seed 0) 28 face pairs of the back pockets and the seat crossed, which the
    self-check must refuse (a cloth engine cannot simulate it); with the Laplacian x4 none did, the Chamfer to the
    teacher 1.02 -> 1.22 mm (the template's 1.91). Returns the mesh, its loss log and what was done.
    """
    from pipeline.geometry.intersections import self_intersection_count

    def crossings(m: DeformMesh) -> int:
        return self_intersection_count(frame.to_world(m.verts), m.faces)

    start = crossings(mesh)
    coarse, history = run_coarse(mesh, frame, guidance, config, generator, progress)
    report: dict[str, int | float] = {"self_intersections": crossings(coarse)}
    factor = config.coarse_tangle_laplacian_factor
    if report["self_intersections"] <= start or not factor:
        return coarse, history, report
    stiffer = replace(config, coarse_weights=replace(config.coarse_weights,
                                                      laplacian=config.coarse_weights.laplacian * factor))
    # progress stays where the first fit ended (never backwards), still giving a cancel its chance each step
    again, again_history = run_coarse(mesh, frame, guidance, stiffer, generator, lambda _: progress(1.0))
    report.update(refit_laplacian_factor=factor, refit_self_intersections=crossings(again))
    if report["refit_self_intersections"] < report["self_intersections"]:
        return again, again_history, report
    return coarse, history, report
