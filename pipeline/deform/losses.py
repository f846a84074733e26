"""Image losses of the deformer: mask (paper Eq. 1), shading RGB (Eq. 3) and normal (Eq. 4)."""

from __future__ import annotations

import torch


def mask_loss(rendered_mask: torch.Tensor, target_mask: torch.Tensor) -> torch.Tensor:
    """MSE between antialiased coverage and the guidance masks, both ``[B, H, W]`` in [0, 1]."""
    return ((rendered_mask - target_mask) ** 2).mean()


def sample_pixels(valid: torch.Tensor, fraction: float, generator: torch.Generator) -> torch.Tensor:
    """A random ``fraction`` of the ``valid`` pixels (bool, any shape), as a bool mask of the same shape.

    The reference shades 75% of pixels per step: a cheap stochastic estimate that also decorrelates steps.
    """
    if not 0.0 < fraction <= 1.0:
        raise ValueError(f"pixel fraction: expected a value in (0, 1], got {fraction}")
    keep = torch.rand(valid.shape, generator=generator) < fraction
    return valid & keep


def rgb_l1_loss(rendered_rgb: torch.Tensor, target_rgb: torch.Tensor) -> torch.Tensor:
    """Mean absolute error between shaded and guidance colours of the sampled pixels, both ``[N, 3]``."""
    if rendered_rgb.shape[0] == 0:
        return rendered_rgb.sum()
    return (rendered_rgb - target_rgb).abs().mean()


def normal_loss(
    rendered_normals: torch.Tensor,
    target_normals: torch.Tensor,
    view_dirs: torch.Tensor,
    pixels: torch.Tensor,
    facing_eps: float,
) -> torch.Tensor:
    """``1 - cos`` between rendered and guidance normals, weighted by ``exp|n_gt · d|`` (reference weighting).

    Only pixels whose guidance normal faces the camera by more than ``-facing_eps`` count (``n_gt · d < eps``,
    the reference's eps = -0.1): grazing guidance normals are the least reliable, and frontal ones the most,
    which the exponential weight also says.

    Args:
        rendered_normals: ``[..., 3]`` interpolated unit normals of the mesh (images or covered-pixel lists).
        target_normals: ``[..., 3]`` guidance unit normals (world frame).
        view_dirs: ``[..., 3]`` unit directions from the camera to the surface.
        pixels: ``[...]`` bool, pixels covered by both the mesh and the guidance.
        facing_eps: the reference's eps.
    """
    facing = (target_normals * view_dirs).sum(-1)
    use = pixels & (facing < facing_eps)
    if not bool(use.any()):
        return rendered_normals.sum() * 0.0
    cos = torch.nn.functional.cosine_similarity(rendered_normals[use], target_normals[use], dim=-1)
    weight = torch.exp(facing[use].abs())
    return (weight * (1.0 - cos)).sum() / weight.sum()
