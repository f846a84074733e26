"""The hole loss (paper §3.3, Eqs. 6-7): keeps the garment's openings open during the fine stage.

Through an opening the camera sees the garment's inside, where the surface faces away from it. The fine stage's
normal guidance cannot show such pixels (a normal estimator, or camera-facing Gaussians, only ever give normals
towards the camera), so without a counterweight it bends the inside round and closes the opening. The hole loss
holds each view's facing-away mask to the one the coarse mesh had.
"""

from __future__ import annotations

import torch


def facing_away_score(normals_px: torch.Tensor, positions_px: torch.Tensor, cam_centers: torch.Tensor) -> torch.Tensor:
    """``n · (x - c) / |x - c|`` per pixel ``[...]``: positive where the surface faces away from the camera.

    Args:
        normals_px: ``[..., 3]`` interpolated unit normals (pixels of any layout: images or covered-pixel lists).
        positions_px: ``[..., 3]`` interpolated world positions.
        cam_centers: ``[..., 3]`` each pixel's camera centre (broadcastable).
    """
    view = positions_px - cam_centers
    view = view / view.norm(dim=-1, keepdim=True).clamp_min(1e-12)
    return (normals_px * view).sum(-1)


def hole_mask(score: torch.Tensor, coverage: torch.Tensor) -> torch.Tensor:
    """Binary facing-away mask (same shape as ``score``) with a straight-through gradient to ``score``.

    The forward value is ``(score > 0)`` on covered pixels; the backward pass treats the step as the identity
    (paper Eq. 7), which points each score in the direction that flips its pixel.

    Args:
        score: ``[...]`` from :func:`facing_away_score`.
        coverage: ``[...]`` 1 where a face covers the pixel, 0 on background (no gradient needed).
    """
    hard = (score > 0).to(score.dtype)
    binary = score + (hard - score).detach()
    return binary * coverage.detach()


def hole_loss(mask: torch.Tensor, reference_mask: torch.Tensor) -> torch.Tensor:
    """MSE between the current facing-away mask and the coarse mesh's, both ``[B, H, W]`` (paper Eq. 6)."""
    return ((mask - reference_mask.detach()) ** 2).mean()
