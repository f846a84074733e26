"""The embedded guide's teacher: a surface of its own, displaced where the spec's details are, rendered as the
target views, and reachable only through the scoring hook ``truth()``."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "guidance"))

from garment_fixtures import skirt_scene  # noqa: E402
from pipeline.guidance.embedded import teacher as teacher_module  # noqa: E402
from pipeline.guidance.embedded.guide import EmbeddedGuidance  # noqa: E402
from pipeline.render.cameras import orbit_cameras  # noqa: E402
from pipeline.render.mesh_raster import rasterize  # noqa: E402


def _relief(guide: EmbeddedGuidance, plain: EmbeddedGuidance) -> tuple[np.ndarray, np.ndarray]:
    """Rest points and the displacement (m, along the template normal) ``guide``'s details add to ``plain``'s."""
    a, b = guide.truth(), plain.truth()
    rest = a.rest_points(a.vertices_m)
    normals = np.asarray(guide._teacher.rest_normals)
    return rest, ((a.vertices_m - b.vertices_m) * normals).sum(1)


def test_the_teacher_is_finer_than_the_template_and_displaced_off_it():
    scene = skirt_scene(details=("pleats",))
    truth = EmbeddedGuidance(scene).truth()
    assert len(truth.faces) >= 4 * len(scene.faces)
    rest = truth.rest_points(truth.vertices_m)
    offset_mm = np.linalg.norm(truth.vertices_m - rest, axis=1) * 1e3
    assert 1.0 < np.mean(offset_mm) < 10.0 and np.max(offset_mm) < 20.0  # folds and pleats: millimetres


def test_a_pockets_ridge_stands_at_the_pockets_position():
    plain = EmbeddedGuidance(skirt_scene(material="polyester"))
    pocketed = EmbeddedGuidance(skirt_scene(material="polyester", details=("pockets",)))
    rest, extra = _relief(pocketed, plain)
    frame = pocketed.look.frame
    u, v = frame.uv(rest)
    shift = pocketed.look.details.pocket_shift_m
    centre_v = frame.loop_height("waist") - 0.15
    front = np.cos(frame.theta(rest)) > 0.5
    inside = front & (np.abs(np.abs(u) - (0.09 + shift * np.sign(u))) < 0.04) & (np.abs(v - centre_v) < 0.04)
    back = np.cos(frame.theta(rest)) < -0.5
    assert inside.sum() > 20
    assert np.median(extra[inside]) == pytest.approx(0.002, abs=3e-4)  # the patch stands 2 mm proud
    assert np.abs(extra[back]).max() < 1e-6  # nothing behind


def test_target_masks_are_the_teachers_not_the_templates():
    guide = EmbeddedGuidance(skirt_scene(details=("pleats", "ruffles")))
    cams = orbit_cameras(np.array([0.0, 30.0]), np.array([0.0, 120.0]), 1.3, 40.0, 160, target=(0.0, 0.72, 0.0))
    target = guide.render_targets(cams, supersample=1).alpha > 0.5
    template = rasterize(torch.as_tensor(guide.vertices, dtype=torch.float32), torch.as_tensor(guide.faces),
                         cameras=cams).coverage > 0
    truth = guide.truth()
    teacher = rasterize(torch.as_tensor(truth.vertices_m, dtype=torch.float32), torch.as_tensor(truth.faces),
                        cameras=cams).coverage > 0
    assert (target != template).sum() > 50  # the silhouette moved with the relief
    assert (target != teacher).float().mean() < 0.2 * (target != template).float().mean()


def test_the_truths_albedo_is_the_named_colour_without_lighting():
    guide = EmbeddedGuidance(skirt_scene(color=("red", (0.8, 0.1, 0.12)), material="polyester"))
    truth = guide.truth()
    points = truth.vertices_m[::7]
    albedo = truth.albedo_srgb(points)
    assert np.allclose(np.median(albedo, axis=0), (0.8, 0.1, 0.12), atol=0.06)
    normals = guide._teacher.rest_normals[::7]
    assert np.allclose(truth.albedo_srgb(points + 0.001 * normals), albedo, atol=1e-6)  # a mm off reads the same


def test_no_guidance_call_a_stage_makes_reaches_the_truth(monkeypatch):
    """Loss, targets, reference views, surface colours, metrics and a few Gaussian steps never build the truth."""
    from pipeline.presets import SplatsConfig
    from pipeline.splats.gaussians import init_from_template
    from pipeline.splats.optimize import Framing, optimise

    guide = EmbeddedGuidance(skirt_scene(details=("pockets", "seams")))

    def forbidden(*args, **kwargs):
        raise AssertionError("the truth was reached from a stage's guidance call")

    monkeypatch.setattr(teacher_module.TeacherTruth, "__init__", forbidden)
    monkeypatch.setattr(EmbeddedGuidance, "truth", forbidden)
    gaussians = init_from_template(guide.vertices, guide.faces, 3000, 0.0005, 0)[0]
    config = SplatsConfig(iterations=3, init_points=3000, resolution_schedule_px=(48,),
                          resolution_steps_at=(0.0,), train_view_pool=4)
    optimise(gaussians, guide, config, Framing.of(guide.vertices, config.fov_deg), 0)
    cams = orbit_cameras(0.0, 0.0, 1.3, 40.0, 48, target=(0.0, 0.72, 0.0))
    guide.reference_views(cams)
    guide.surface_rgb(guide.vertices[:10], guide.normals[:10])
    guide.metrics()


def test_texture_scores_read_the_albedo_in_the_garments_own_uvs():
    """A texture baked from the truth's albedo scores high against it; one flat colour, or a shifted print, low."""
    from pipeline.guidance.scoring import texture_scores
    from pipeline.texture.bake import bake_texture
    from pipeline.texture.uv import unwrap

    guide = EmbeddedGuidance(skirt_scene(pattern="stripes", material="polyester",
                                         colors=[("red", (0.8, 0.1, 0.12)), ("white", (0.95, 0.95, 0.95))]))
    truth = guide.truth()
    mesh = unwrap(guide.vertices, guide.faces, 512, 4)
    baked, _ = bake_texture(truth.albedo_srgb, mesh, 512, 8)
    right = texture_scores(mesh.vertices_m, mesh.faces, mesh.uvs, baked, truth, count=8000)
    shifted, _ = bake_texture(lambda p: truth.albedo_srgb(p + np.array([0.0, 0.02, 0.0])), mesh, 512, 8)
    wrong = texture_scores(mesh.vertices_m, mesh.faces, mesh.uvs, shifted, truth, count=8000)
    assert right["psnr_vs_albedo_db"] > 22.0
    assert right["psnr_vs_albedo_db"] > right["flat_colour_psnr_vs_albedo_db"] + 8.0
    assert wrong["psnr_vs_albedo_db"] < right["psnr_vs_albedo_db"] - 6.0
