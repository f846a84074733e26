"""The fine stage's early stop on held-out views (pipeline.deform.early_stop)."""

from dataclasses import replace

import numpy as np
import torch

from pipeline.deform.early_stop import HeldOutCheckpoints
from pipeline.deform.fine import run_fine
from pipeline.deform.frame import UnitFrame
from pipeline.deform.known_garment import detailed_garment, render_guidance
from pipeline.deform.mesh_state import DeformMesh
from pipeline.deform.self_check import improves, view_agreement
from pipeline.geometry import boundary_loops
from pipeline.presets import DeformConfig
from pipeline.render.cameras import paper_views

from .meshes import tube


def _tube_case():
    verts, faces = tube(n_around=16, n_rows=6, radius=0.25, height=0.6)
    frame = UnitFrame.fit(verts)
    loops = boundary_loops(faces)
    mesh = DeformMesh(frame.to_unit(verts), faces, {"waist": loops[0], "hem": loops[1]})
    return verts, faces, frame, mesh


def test_checkpoints_keep_the_best_state_and_stop_after_patience_misses():
    verts, faces, frame, _ = _tube_case()
    views = render_guidance(verts, faces, paper_views(2.0, 30.0, 32)[:4], lidded_openings=False)
    truth_unit = frame.to_unit(verts)
    swollen = frame.to_unit(verts * np.array([1.15, 1.0, 1.15]))
    shrunk = frame.to_unit(verts * np.array([0.85, 1.0, 0.85]))
    slightly_swollen = frame.to_unit(verts * np.array([1.05, 1.0, 1.05]))
    reference = view_agreement(frame.to_world(slightly_swollen), faces, views)
    checks = HeldOutCheckpoints(views, frame, faces, patience=2, reference=reference)
    assert not checks.observe(10, swollen)  # worse than the reference: one miss, the input still the best
    assert checks.best_step == 0 and checks.best_verts_unit is None
    assert not checks.observe(20, truth_unit)  # better: the new best, the misses start again
    assert checks.best_step == 20
    assert not checks.observe(30, shrunk)  # one miss
    assert checks.observe(40, swollen)  # two in a row: stop
    np.testing.assert_array_equal(checks.best_verts_unit, truth_unit)
    assert [c["step"] for c in checks.log] == [10, 20, 30, 40]
    assert checks.log[1]["mask_iou"] > 0.99 > reference["mask_iou"] > checks.log[0]["mask_iou"]
    assert checks.report(40) == {"steps_run": 40, "best_step": 20, "reference": reference, "checks": checks.log}


def test_fine_stage_stops_and_hands_on_its_input_when_no_step_beats_it():
    """Judged on views of the coarse mesh itself, every step can only move it away: the stage stops after
    patience x check_every steps and returns the coarse mesh itself."""
    verts, faces, frame, mesh = _tube_case()
    cameras = paper_views(2.0, 30.0, 32)
    known_v, known_f = detailed_garment(verts, faces)
    fit_views = render_guidance(known_v, known_f, cameras[:8])
    judge = render_guidance(verts, faces, cameras[8:12], lidded_openings=False)
    config = replace(DeformConfig(), fine_iterations=100, fine_check_every=5, fine_views_per_step=4,
                     shader_hidden=16, render_size_px=32)
    reference = view_agreement(verts, faces, judge)
    checks = HeldOutCheckpoints(judge, frame, faces, patience=2, reference=reference)
    out, log = run_fine(mesh, frame, fit_views, config, torch.Generator().manual_seed(0), checkpoints=checks)
    assert len(log) == 10
    assert checks.best_step == 0
    assert out is mesh
    assert all(c["error"] > reference["error"] for c in checks.log)


def test_fine_stage_that_keeps_improving_runs_every_step():
    """Judged on views of the garment it is fitted to, the fine stage gets nearer at each check and runs to the end,
    handing on the last state."""
    verts, faces, frame, mesh = _tube_case()
    cameras = paper_views(2.0, 30.0, 32)
    known_v, known_f = detailed_garment(verts, faces, pleat_depth_m=0.0, fold_depth_m=0.0, flare_m=0.06)
    views = render_guidance(known_v, known_f, cameras)
    config = replace(DeformConfig(), fine_iterations=30, fine_check_every=10, fine_views_per_step=4, fine_lr=4e-3,
                     shader_hidden=16, fine_weights=replace(DeformConfig().fine_weights, shading=0.0, normal=0.0))
    judge = views.select(torch.arange(8, 12))
    reference = view_agreement(verts, faces, judge)
    checks = HeldOutCheckpoints(judge, frame, faces, patience=1, reference=reference)
    out, log = run_fine(mesh, frame, views.select(torch.arange(8)), config, torch.Generator().manual_seed(0),
                        checkpoints=checks)
    assert len(log) == 30
    assert checks.best_step == 30
    np.testing.assert_allclose(out.verts, checks.best_verts_unit)
    assert checks.log[-1]["error"] < checks.log[0]["error"] < reference["error"]


def test_a_tangled_state_is_never_the_best_however_well_it_matches_the_views():
    from pipeline.geometry.intersections import self_intersection_count

    verts, faces, frame, _ = _tube_case()
    views = render_guidance(verts, faces, paper_views(2.0, 30.0, 32)[:4], lidded_openings=False)
    twisted = verts.copy()
    a, b = 2 * 16 + 3, 2 * 16 + 4  # two neighbours of the third row swapped: their faces fold through each other
    twisted[[a, b]] = twisted[[b, a]]
    assert self_intersection_count(twisted, faces) > 0
    reference = view_agreement(verts * np.array([1.1, 1.0, 1.1]), faces, views)
    checks = HeldOutCheckpoints(views, frame, faces, patience=2, reference=reference)
    checks.observe(10, frame.to_unit(twisted))
    # its silhouette and nearly all its normals are the tube's: better than the reference in every figure
    assert improves({k: v for k, v in checks.log[0].items() if k != "crosses"}, reference)
    assert checks.log[0]["crosses"] and checks.best_step == 0
    checks.observe(20, frame.to_unit(verts))
    assert checks.best_step == 20 and not checks.log[1]["crosses"]
