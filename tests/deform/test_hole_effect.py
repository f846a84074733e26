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


def test_hole_loss_reopens_a_squeezed_opening():
    n_around = 20
    verts, faces = tube(n_around=n_around, n_rows=8, radius=0.25, height=0.6)
    loops = boundary_loops(faces)
    waist = max(loops, key=lambda loop: verts[loop, 1].mean())
    openings = {"waist": waist, "hem": min(loops, key=lambda loop: verts[loop, 1].mean())}
    frame = UnitFrame.fit(verts)
    guidance = render_guidance(verts, faces, paper_views(2.0, 30.0, 48))
    reference = facing_away_masks(DeformMesh(frame.to_unit(verts), faces, openings), frame, guidance)
    squeezed = DeformMesh(frame.to_unit(_funnel(verts, 3, n_around, 0.35)), faces, openings)
    before = facing_away_masks(squeezed, frame, guidance)
    out, _ = run_fine(squeezed, frame, guidance, HOLE_ONLY, torch.Generator().manual_seed(0),
                      reference_holes=reference)
    iou = [mask_iou(facing_away_masks(m, frame, guidance).numpy() > 0.5, reference.numpy() > 0.5)
           for m in (squeezed, out)]
    perimeter = [loop_perimeter(m.verts, m.openings["waist"]) for m in (squeezed, out)]
    assert perimeter[1] > 1.05 * perimeter[0]
    assert iou[1] > iou[0] + 0.005
