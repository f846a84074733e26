"""Small scenes shared by the render tests."""

from __future__ import annotations

import numpy as np
import torch
import trimesh

from pipeline.render.cameras import orbit_cameras


def front_camera(size_px: int = 32, distance_m: float = 2.0, fov_deg: float = 40.0):
    """One camera on +Z looking at the origin."""
    return orbit_cameras(0.0, 0.0, distance_m, fov_deg, size_px)


def quad(z_m: float, half_m: float, dtype=torch.float64) -> tuple[torch.Tensor, torch.Tensor]:
    """A square in the plane z = ``z_m`` facing +Z, two triangles."""
    verts = torch.tensor([[-half_m, -half_m, z_m], [half_m, -half_m, z_m], [half_m, half_m, z_m],
                          [-half_m, half_m, z_m]], dtype=dtype)
    faces = torch.tensor([[0, 1, 2], [0, 2, 3]])
    return verts, faces


def icosphere(subdivisions: int = 2, radius_m: float = 0.5, dtype=torch.float32):
    sphere = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius_m)
    return torch.tensor(np.asarray(sphere.vertices), dtype=dtype), torch.tensor(np.asarray(sphere.faces))
