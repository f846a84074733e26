"""Training and scoring views: views.npz plus fresh renders of gaussians.ply, framed like views.npz."""

from __future__ import annotations

import numpy as np
import torch
import trimesh

from texture_scenes import write_stage_inputs
from texture_scenes import open_tube, stripe_colour
from pipeline.render.gaussian_project import rgb_to_sh_dc
from pipeline.render.mesh_raster import rasterize
from pipeline.render.splat_ply import SplatCloud, write_splat_ply
from pipeline.texture.views import look_target, training_and_held_out


def _write_tube_gaussians(path, count=9000, sigma_m=0.008):
    vertices, faces, _ = open_tube()
    points, _ = trimesh.sample.sample_surface_even(trimesh.Trimesh(vertices, faces, process=False), count, seed=0)
    points = torch.as_tensor(points, dtype=torch.float32)
    n = len(points)
    cloud = SplatCloud(means=points, quats=torch.tensor([[1.0, 0, 0, 0]]).repeat(n, 1),
                       scales=torch.full((n, 3), sigma_m), opacities=torch.full((n,), 0.95),
                       sh=rgb_to_sh_dc(stripe_colour(points))[:, None, :])
    write_splat_ply(path, cloud)


def test_look_target_finds_the_rig_centre():
    from texture_scenes import ring_cameras

    cams = ring_cameras(12, 32)
    np.testing.assert_allclose(look_target(cams), np.zeros(3), atol=1e-5)


def test_gaussian_renders_extend_training_and_score_held_out_views(tmp_path):
    write_stage_inputs(tmp_path, size_px=64, n_views=8)
    _write_tube_gaussians(tmp_path / "gaussians.ply")
    train, held_out = training_and_held_out(tmp_path, train_views=12, held_out=2, seed=0)
    assert len(train) == 12 and len(held_out) == 2
    assert train.rgb.shape == (12, 64, 64, 3) and held_out.mask.shape == (2, 64, 64)

    vertices, faces, _ = open_tube()
    coverage = rasterize(torch.as_tensor(vertices, dtype=torch.float32), torch.as_tensor(faces),
                         cameras=held_out.cameras).coverage
    both = (coverage > 0) & (held_out.mask > 0)
    iou = float(both.sum() / ((coverage > 0) | (held_out.mask > 0)).sum())
    assert iou > 0.8  # the renders stand where views.npz's cameras stood
    extra = train.mask[8:]
    assert float(extra.mean()) > 0.05  # the extra training renders see the garment too
