"""The normal estimator contract."""

from __future__ import annotations

import abc
from dataclasses import dataclass

import torch

from pipeline.render.cameras import Cameras


@dataclass
class NormalInputs:
    """What an estimator may look at: the views and what the Gaussians rendered for them."""

    cameras: Cameras
    rgb: torch.Tensor
    """``[B, H, W, 3]`` colour in [0, 1]."""
    alpha: torch.Tensor
    """``[B, H, W]`` Gaussian opacity."""
    rendered_normals: torch.Tensor | None = None
    """``[B, H, W, 3]`` world normals composited from the Gaussians (length <= alpha), if rendered."""


class NormalEstimator(abc.ABC):
    """Per-pixel world-space normals for a batch of views."""

    @abc.abstractmethod
    def estimate(self, inputs: NormalInputs) -> torch.Tensor:
        """``[B, H, W, 3]`` unit world normals facing the camera (zero where nothing is seen)."""


def unit_or_zero(normals: torch.Tensor, eps: float = 1e-6) -> torch.Tensor:
    """Normalise ``[..., 3]`` vectors, leaving (near-)zero ones at zero."""
    length = normals.norm(dim=-1, keepdim=True)
    return torch.where(length > eps, normals / length.clamp_min(eps), torch.zeros_like(normals))


def camera_to_world_normals(normals_cv: torch.Tensor, cameras: Cameras) -> torch.Tensor:
    """``[B, H, W, 3]`` OpenCV camera-frame directions -> world frame (rotation only)."""
    rot = cameras.rotations.to(normals_cv.dtype)  # world -> camera
    return torch.einsum("bji,bhwj->bhwi", rot, normals_cv)
