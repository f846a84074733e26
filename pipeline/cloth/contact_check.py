"""Whether cloth crosses a solid (or itself): ipctk's intersection test, independent of the engine that moved it."""

from __future__ import annotations

import ipctk
import numpy as np


def cloth_crosses(cloth_m: np.ndarray, cloth_faces: np.ndarray, solid_m: np.ndarray, solid_faces: np.ndarray) -> bool:
    """True when a cloth edge passes through a solid or cloth triangle, or a solid edge through a cloth triangle
    (solid-solid pairs are ignored: a body may touch itself)."""
    n = len(cloth_m)
    faces = np.concatenate([np.asarray(cloth_faces), np.asarray(solid_faces) + n]).astype(np.int32)
    edges = np.unique(np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1), axis=0)
    points = np.asfortranarray(np.concatenate([cloth_m, solid_m]), dtype=np.float64)
    mesh = ipctk.CollisionMesh(points, np.asfortranarray(edges, dtype=np.int32), np.asfortranarray(faces))
    mesh.can_collide = ipctk.make_static_obstacle_filter(n)
    return bool(ipctk.has_intersections(mesh, points))
