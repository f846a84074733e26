"""The texture fit draws each pixel by how squarely its view sees the face under it (``pipeline.texture.fit``).

The scene: a flat mesh, and views of a striped surface 6 mm in front of it (the relief a mesh lacks). Cast onto
the mesh, an oblique view's stripes land 6 mm x tan(angle) off their place; the true colour of a mesh point is
the colour straight in front of it. Scored against that truth, not against the views.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from pipeline.presets import get_preset
from pipeline.render.cameras import orbit_cameras
from pipeline.render.mesh_raster import rasterize
from pipeline.texture.field import TextureField
from pipeline.texture.fit import PixelSamples, fit_field, surface_samples, view_weights

HALF_M = 0.15
RELIEF_M = 0.006
STRIPE_PERIOD_M = 0.06


def plane(z_m: float, cells: int = 24) -> tuple[torch.Tensor, torch.Tensor]:
    """A square facing +z (the azimuth-0 camera) at depth ``z_m``, split into ``cells`` x ``cells`` quads."""
    g = np.linspace(-HALF_M, HALF_M, cells + 1)
    x, y = np.meshgrid(g, g)
    verts = np.stack([x.ravel(), y.ravel() + 1.0, np.full(x.size, z_m)], axis=1)
    i = np.arange(cells)[:, None] * (cells + 1) + np.arange(cells)[None, :]
    a, b, c, d = i.ravel(), i.ravel() + 1, i.ravel() + cells + 1, i.ravel() + cells + 2
    faces = np.concatenate([np.stack([a, b, d], 1), np.stack([a, d, c], 1)])
    return torch.as_tensor(verts, dtype=torch.float32), torch.as_tensor(faces)


def stripe_rgb(x_m: torch.Tensor) -> torch.Tensor:
    """Navy and white stripes across x with sharp edges."""
    white = (torch.remainder(x_m, STRIPE_PERIOD_M) < STRIPE_PERIOD_M / 2)[:, None].float()
    return white * torch.tensor([1.0, 1.0, 1.0]) + (1 - white) * torch.tensor([0.1, 0.1, 0.4])


def views_of_relief(cameras) -> tuple[torch.Tensor, torch.Tensor]:
    """rgb ``[B, H, W, 3]`` and mask of the striped surface ``RELIEF_M`` in front of the mesh."""
    verts, faces = plane(RELIEF_M)
    raster = rasterize(verts, faces, cameras=cameras)
    hit = (raster.fg_bary[..., None] * verts[raster.faces[raster.fg_face]]).sum(1)
    b, h, w = raster.shape
    rgb = torch.ones(b * h * w, 3)
    rgb[raster.fg_index] = stripe_rgb(hit[:, 0])
    return rgb.reshape(b, h, w, 3), raster.coverage.reshape(b, h, w).float()


@pytest.fixture(scope="module")
def scene():
    # one head-on view, and oblique ones from both sides at 55-70 deg (as an orbit rig sees a garment's sides)
    azimuths = [0.0, -70.0, -62.0, -55.0, 55.0, 62.0, 70.0]
    cameras = orbit_cameras(0.0, azimuths, 0.8, 40.0, 256, (0.0, 1.0, 0.0))
    rgb, mask = views_of_relief(cameras)
    verts, faces = plane(0.0)
    return verts, faces, surface_samples(verts, faces, cameras, rgb, mask)


def albedo_psnr_db(field: TextureField) -> float:
    """The field at points of the mesh against the stripe straight in front of each."""
    g = torch.linspace(-HALF_M * 0.8, HALF_M * 0.8, 200)
    x, y = torch.meshgrid(g, g, indexing="xy")
    points = torch.stack([x.ravel(), y.ravel() + 1.0, torch.zeros(x.numel())], dim=1)
    with torch.no_grad():
        mse = float(((field(points) - stripe_rgb(points[:, 0])) ** 2).mean())
    return 10.0 * np.log10(1.0 / mse)


def fitted_psnr_db(scene, power: float) -> float:
    verts, _, samples = scene
    config = dataclasses.replace(get_preset("draft").texture, view_weight_power=power, iterations=150,
                                 pixels_per_step=8192)
    field = TextureField.around(verts.numpy(), config, 0)
    fit_field(field, samples, config, seed=0)
    return albedo_psnr_db(field)


def test_a_face_s_most_head_on_view_weighs_one():
    samples = PixelSamples(torch.zeros(5, 3), torch.zeros(5, 3), torch.zeros(5, dtype=torch.long),
                           torch.zeros(5, 3), view_cos=torch.tensor([1.0, 0.5, 0.25, 0.5, 0.0]),
                           face=torch.tensor([0, 0, 1, 1, 2]))
    weights = view_weights(samples, 2.0)
    # face 0: 1 and (0.5/1)^2; face 1: (0.25/0.5)^2 and 1; face 2, seen only along its plane: its best, 1
    assert torch.allclose(weights, torch.tensor([1.0, 0.25, 0.25, 1.0, 1.0], dtype=torch.float64))
    assert view_weights(samples, 0.0) is None


def test_the_samples_carry_each_pixel_s_angle_to_the_mesh(scene):
    _, faces, samples = scene
    assert samples.view_cos is not None and samples.face is not None
    assert len(samples.view_cos) == len(samples) and int(samples.face.max()) < len(faces)
    # the head-on view sees the plane at cos ~1; the 70 deg views at ~cos(70) = 0.34 (0.3 at the far edge)
    first = samples.view == 0
    assert float(samples.view_cos[first].min()) > 0.95
    assert float(samples.view_cos[samples.view == 1].max()) < 0.45


def test_head_on_views_keep_a_print_sharp_on_a_mesh_off_the_surface(scene):
    even = fitted_psnr_db(scene, 0.0)
    weighted = fitted_psnr_db(scene, 8.0)
    # every pixel alike, the six oblique views (6 mm x tan(55-70 deg) = 9-16 mm off, half a stripe) outvote the
    # head-on one; weighted, the head-on view sets the stripes
    assert weighted > even + 3.0, (even, weighted)
    assert weighted > 14.0, weighted
