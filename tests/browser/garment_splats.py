"""Gaussian splats on the viewer tests' garment (the open tube of garment_glb.py), written by the project's .spz and
PLY writers: the splat view must draw them where the mesh is."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from pipeline.render.gaussian_project import rgb_to_sh_dc
from pipeline.render.splat_ply import SplatCloud, write_splat_ply
from pipeline.render.spz import write_spz
from tests.browser.garment_glb import TUBE_BOTTOM_M, TUBE_RADIUS_M, TUBE_TOP_M

SPLAT_RGB = (200, 40, 40)
"""A red neither of the tube's texture colours has: pixels of this hue are the splats'."""


def tube_cloud(n: int = 6000, seed: int = 0, rgb=SPLAT_RGB, offset_m=(0.0, 0.0, 0.0)) -> SplatCloud:
    """``n`` flat Gaussians on the tube's surface, tangent to it, in one colour."""
    rng = np.random.default_rng(seed)
    angle = rng.uniform(0.0, 2.0 * np.pi, n)
    height = rng.uniform(TUBE_BOTTOM_M, TUBE_TOP_M, n)
    means = np.stack([TUBE_RADIUS_M * np.cos(angle), height, TUBE_RADIUS_M * np.sin(angle)], axis=1)
    means += np.asarray(offset_m)
    # Rotate the local z axis onto the outward normal (cos a, 0, sin a): a turn about y by (90 deg - a).
    half = (np.pi / 2 - angle) / 2
    quats = np.stack([np.cos(half), np.zeros(n), np.sin(half), np.zeros(n)], axis=1)  # w x y z
    spacing_m = np.sqrt(2 * np.pi * TUBE_RADIUS_M * (TUBE_TOP_M - TUBE_BOTTOM_M) / n)
    scales = np.tile([spacing_m, spacing_m, spacing_m * 0.1], (n, 1))
    colours = torch.tensor(np.tile(np.asarray(rgb) / 255.0, (n, 1)), dtype=torch.float32)
    return SplatCloud(
        means=torch.tensor(means, dtype=torch.float32), quats=torch.tensor(quats, dtype=torch.float32),
        scales=torch.tensor(scales, dtype=torch.float32), opacities=torch.full((n,), 0.9),
        sh=rgb_to_sh_dc(colours)[:, None, :],
    )


def write_tube_splats(path: Path, **kwargs) -> SplatCloud:
    """The tube's Gaussians as .spz or 3DGS .ply, by ``path``'s extension; returns what was written."""
    cloud = tube_cloud(**kwargs)
    (write_spz if path.suffix == ".spz" else write_splat_ply)(path, cloud)
    return cloud
