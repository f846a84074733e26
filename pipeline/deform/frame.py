"""The unit frame the deformer optimises in: losses and learning rates then do not depend on garment size."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch


@dataclass(frozen=True)
class UnitFrame:
    """``unit = (world - centre) * scale``: the template's bounding-box centre at the origin, within the unit ball."""

    centre: np.ndarray
    scale: float

    @classmethod
    def fit(cls, verts_world: np.ndarray) -> "UnitFrame":
        """The frame of ``verts_world`` ``[V, 3]`` metres."""
        lo, hi = verts_world.min(0), verts_world.max(0)
        centre = 0.5 * (lo + hi)
        radius = float(np.linalg.norm(verts_world - centre, axis=1).max())
        return cls(centre=centre, scale=1.0 / max(radius, 1e-9))

    def to_unit(self, verts_world: np.ndarray) -> np.ndarray:
        return (verts_world - self.centre) * self.scale

    def to_world(self, verts_unit: np.ndarray) -> np.ndarray:
        return verts_unit / self.scale + self.centre

    def to_world_torch(self, verts_unit: torch.Tensor) -> torch.Tensor:
        centre = torch.as_tensor(self.centre, dtype=verts_unit.dtype)
        return verts_unit / self.scale + centre

    def to_unit_torch(self, verts_world: torch.Tensor) -> torch.Tensor:
        centre = torch.as_tensor(self.centre, dtype=verts_world.dtype)
        return (verts_world - centre) * self.scale
