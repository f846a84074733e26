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
            params.base + displacement, mesh.topology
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
