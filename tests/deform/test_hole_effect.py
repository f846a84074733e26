"""The hole loss through the real renderer: an opening pulled shut is pushed back open."""

import numpy as np
import torch

from pipeline.deform.fine import facing_away_masks, run_fine
from pipeline.deform.frame import UnitFrame
from pipeline.deform.known_garment import render_guidance
from pipeline.deform.mesh_state import DeformMesh
from pipeline.deform.metrics import loop_perimeter, mask_iou
from pipeline.geometry import boundary_loops
from pipeline.presets import DeformConfig, DeformLossWeights
from pipeline.render.cameras import paper_views

from .meshes import tube

HOLE_ONLY = DeformConfig(
    fine_iterations=30, fine_views_per_step=6, fine_lr=4e-3, shader_hidden=16,
    fine_weights=DeformLossWeights(mask=0.0, normal_consistency=0.0, laplacian=0.0, hole=2.0),
)
"""The hole loss alone moves the mesh."""


def _funnel(verts: np.ndarray, top_rows: int, n_around: int, squeeze: float) -> np.ndarray:
    """The tube with its top rows drawn in towards the axis: the waist opening partly closed."""
    out = verts.copy()
    rows = len(verts) // n_around
    for r in range(rows - top_rows, rows):
        t = (r - (rows - top_rows) + 1) / top_rows
        ring = slice(r * n_around, (r + 1) * n_around)
        out[ring, [0, 2]] *= 1.0 - squeeze * t
    return out


def _squeezed_case():
    n_around = 20
    verts, faces = tube(n_around=n_around, n_rows=8, radius=0.25, height=0.6)
    loops = boundary_loops(faces)
    waist = max(loops, key=lambda loop: verts[loop, 1].mean())
    openings = {"waist": waist, "hem": min(loops, key=lambda loop: verts[loop, 1].mean())}
    frame = UnitFrame.fit(verts)
    guidance = render_guidance(verts, faces, paper_views(2.0, 30.0, 48))
    reference = facing_away_masks(DeformMesh(frame.to_unit(verts), faces, openings), frame, guidance)
    squeezed = DeformMesh(frame.to_unit(_funnel(verts, 3, n_around, 0.35)), faces, openings)
    outward = squeezed.verts[waist].copy()
    outward[:, 1] = 0.0
    direction = np.zeros_like(squeezed.verts)
    direction[waist] = outward / np.linalg.norm(outward, axis=1, keepdims=True)
    return squeezed, frame, guidance, reference, direction


def test_hole_loss_reopens_a_squeezed_opening():
    squeezed, frame, guidance, reference, _ = _squeezed_case()
    out, _ = run_fine(squeezed, frame, guidance, HOLE_ONLY, torch.Generator().manual_seed(0),
                      reference_holes=reference)
    iou = [mask_iou(facing_away_masks(m, frame, guidance).numpy() > 0.5, reference.numpy() > 0.5)
           for m in (squeezed, out)]
    perimeter = [loop_perimeter(m.verts, m.openings["waist"]) for m in (squeezed, out)]
    assert perimeter[1] > 1.05 * perimeter[0]
    assert iou[1] > iou[0] + 0.005


def _hole_loss_at(mesh, frame, guidance, reference, verts, edge):
    from dataclasses import replace

    from pipeline.deform.fine import hole_image
    from pipeline.deform.hole import hole_loss
    from pipeline.deform.render_ops import render_geometry

    config = replace(DeformConfig(), hole_edge_gradients=edge)
    render = render_geometry(frame.to_world_torch(verts), mesh.faces_torch, guidance.cameras, True, mesh.edges)
    return hole_loss(hole_image(render, config), reference)


def test_rim_gradient_of_the_hole_loss_matches_finite_differences_and_the_straight_through_one_does_not():
    mesh, frame, guidance, reference, direction = _squeezed_case()
    step = 0.01  # unit frame: ~ a quarter pixel at 48 px
    fd = []
    slope = {}
    for edge in (True, False):
        verts = torch.tensor(mesh.verts, dtype=torch.float64, requires_grad=True)
        _hole_loss_at(mesh, frame, guidance, reference, verts, edge).backward()
        slope[edge] = float((verts.grad.numpy() * direction).sum())
        losses = [float(_hole_loss_at(mesh, frame, guidance, reference, torch.tensor(mesh.verts + s * direction),
                                      edge).detach()) for s in (step, -step)]
        fd.append((losses[0] - losses[1]) / (2 * step))
    # Widening the squeezed waist lowers the loss (the forward value is the same binary mask either way).
    assert fd[0] < 0 and fd[1] < 0 and abs(fd[0] - fd[1]) < 0.2 * abs(fd[0])
    # With rim gradients the derivative along "open the rim" is the measured one...
    assert 1.5 * fd[0] < slope[True] < 0.6 * fd[0]
    # ...the straight-through estimate alone sees under a fifth of it: the rim barely moves.
    assert fd[1] * 0.2 < slope[False] <= 0.0
