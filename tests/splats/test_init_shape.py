"""Colour-aware initialisation: discs narrow across print edges, sharp initial colours, and the premultiplied
term of the embedded loss that keeps white-on-white prints opaque."""

from __future__ import annotations

import dataclasses

import numpy as np
import torch

from garment_fixtures import skirt_scene
from pipeline.geometry.normals import tangent_frame
from pipeline.guidance.base import RenderedViews
from pipeline.guidance.embedded.guide import EmbeddedGuidance, EmbeddedOptions, TargetViews
from pipeline.presets import get_preset
from pipeline.render.cameras import orbit_cameras
from pipeline.render.gaussian_project import quat_to_rotmat
from pipeline.splats.gaussians import GaussianSet
from pipeline.splats.init_shape import colour_structure, edge_aspect, shape_across_edges
from pipeline.splats.stage import initial_gaussians


def _stripes_along_x(points: np.ndarray) -> np.ndarray:
    """White for y in [0, 0.02) of every 0.05 m, red elsewhere, with 4 mm linear ramps (a print edge)."""
    x = np.mod(points[:, 1], 0.05)
    inside = np.clip(np.minimum(x, 0.02 - x) / 0.004 + 0.5, 0.0, 1.0)
    inside = np.where(x > 0.035, np.clip((x - 0.05) / 0.004 + 0.5, 0.0, 1.0), inside)
    red, white = np.array([0.8, 0.1, 0.1]), np.ones(3)
    return red + inside[:, None] * (white - red)


def test_discs_cross_edges_narrowly_and_keep_their_area():
    # Points on the plane z = 0 (normal +z), at stripe edges (y = 0, 0.02) and in flat colour (y = 0.01, 0.035).
    ys = np.array([0.0, 0.02, 0.01, 0.035])
    points = np.stack([np.full(4, 0.3), ys, np.zeros(4)], axis=1)
    normals = np.tile([[0.0, 0.0, 1.0]], (4, 1))
    spacing = 0.006
    structure = colour_structure(_stripes_along_x, points, tangent_frame(normals), 0.5 * spacing)
    g = GaussianSet(torch.zeros(4, 3), torch.zeros(4, 3), torch.zeros(4, 4), torch.zeros(4), torch.zeros(4, 3))
    aspect = shape_across_edges(g, normals, spacing, structure, max_aspect=2.5)
    assert np.allclose(aspect[:2], 2.5, atol=0.05) and np.allclose(aspect[2:], 1.0, atol=1e-6)
    rot = quat_to_rotmat(g.quats).numpy()
    across = rot[:, :, 0]  # the first axis carries the narrow scale
    assert np.all(np.abs(across[:2, 1]) > 0.99)  # across the stripes is along y
    assert np.allclose(np.abs(rot[:, 2, 2]), 1.0, atol=1e-5)  # still flat on the plane
    s = g.scales.numpy()
    assert np.allclose(s[:2, 0] * 2.5, s[:2, 1] / 2.5, rtol=1e-4)
    assert np.allclose(s[:, 0] * s[:, 1], (0.6 * spacing) ** 2, rtol=1e-4)  # same area: same coverage


def test_corners_stay_round():
    """Where colour changes both ways (a plaid crossing) no direction is an edge: aspect 1."""
    _, across, along = colour_structure(lambda p: np.stack([p[:, 0] + p[:, 1]] * 3, axis=1) * 100,
                                        np.zeros((1, 3)), (np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]])), 0.003)
    # A diagonal ramp is a straight edge (one direction only), so it is squeezed ...
    assert edge_aspect(across, along, 0.5, 3.0)[0] > 2.9
    _, across, along = colour_structure(lambda p: np.stack([np.abs(p[:, 0]) + np.abs(p[:, 1])] * 3, axis=1) * 100,
                                        np.zeros((1, 3)), (np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]])), 0.003)
    # ... while a cone tip (changes equally along both tangents) is not.
    assert edge_aspect(across, along, 0.5, 3.0)[0] < 1.01


def _in_between(colours: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Fraction of colours more than 15% of the way from both ``a`` and ``b`` along the segment a-b."""
    t = ((colours - a) @ (b - a)) / float((b - a) @ (b - a))
    return float(((t > 0.15) & (t < 0.85)).mean())


def test_initial_colours_keep_print_edges_sharp_and_discs_follow_the_stripes():
    scene = skirt_scene(pattern="stripes", colors=[("red", (0.8, 0.1, 0.12)), ("white", (1.0, 1.0, 1.0))])
    guide = EmbeddedGuidance(scene)
    config = dataclasses.replace(get_preset("draft").splats, init_points=3000)
    sharp = initial_gaussians(scene, guide, config, seed=0)
    blurred = initial_gaussians(scene, guide, dataclasses.replace(config, init_colour_footprint=1.0,
                                                                   init_edge_aspect=1.0), seed=0)
    lit_red, lit_white = np.median(sharp.colors.numpy()[sharp.colors.numpy()[:, 1] < 0.3], 0), np.ones(3)
    assert _in_between(sharp.colors.numpy(), lit_red, lit_white) < 0.8 * _in_between(
        blurred.colors.numpy(), lit_red, lit_white)
    # Stripes run round the skirt, so where a disc is squeezed its narrow axis points up or down the skirt.
    scales = sharp.scales.numpy()
    squeezed = scales[:, 1] / scales[:, 0] > 2.0
    assert squeezed.mean() > 0.1
    rot = quat_to_rotmat(sharp.quats).numpy()
    assert np.median(np.abs(rot[squeezed, 1, 0])) > 0.9  # first axis ~ +-Y
    assert np.allclose(blurred.scales.numpy()[:, 0], blurred.scales.numpy()[:, 1])


def test_premultiplied_term_charges_a_white_print_for_going_transparent():
    scene = skirt_scene()
    cams = orbit_cameras(0.0, np.array([0.0]), 1.6, 40.0, 24, (0.0, 0.72, 0.0))
    white = torch.ones(1, 24, 24, 3)
    target_alpha = torch.ones(1, 24, 24)
    for weight, expect_rgb_charge in ((0.0, False), (0.5, True)):
        guide = EmbeddedGuidance(scene, EmbeddedOptions(premultiplied_weight=weight, mask_weight=1.0, normal_weight=0.0))
        # Targets: an all-white, fully covered view (a white stripe over the white background).
        guide.render_targets = lambda cameras, supersample=None: TargetViews(white, target_alpha, torch.zeros(1, 24, 24, 3))
        alpha = torch.full((1, 24, 24), 0.5, requires_grad=True)
        rgb = white.clone()  # over white, half-transparent white looks exactly like opaque white
        loss = guide.loss(RenderedViews(cams, rgb, alpha, None), 0.5)
        assert np.isclose(loss.terms["rgb_l1"], 0.25 if expect_rgb_charge else 0.0, atol=1e-6)
        loss.total.backward()
        mask_only = 2 * 0.5 / alpha.numel()  # d/d alpha of the mask MSE alone (per pixel)
        grad = float(-alpha.grad.mean())
        assert (grad > 1.5 * mask_only) == expect_rgb_charge
