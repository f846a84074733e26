"""Whether cloth crosses a solid (or itself): ipctk's intersection test, independent of the engine that moved it."""

from __future__ import annotations

import ipctk
import numpy as np


def bump_clearance_m(edge_len_m: float | np.ndarray, body_radius_m: float) -> float | np.ndarray:
    """How far cloth vertices must stay from a body so no convex bump of radius R rises between them through a
    triangle of edge L: the bump is L^2 / 8R high (plus a millimetre). The engine's contact is cloth vertex against
    body triangle, and the judges' checks test edges too."""
    return edge_len_m**2 / (8.0 * body_radius_m) + 1.0e-3


def stacked(cloth_m: np.ndarray, solid_m: np.ndarray) -> np.ndarray:
    """Cloth vertices then solid vertices, as ipctk takes them."""
    return np.asfortranarray(np.concatenate([cloth_m, solid_m]), dtype=np.float64)


def cloth_solid_mesh(cloth_m, cloth_faces, solid_m, solid_faces) -> ipctk.CollisionMesh:
    """Cloth + solid as one ipctk mesh, cloth vertices first; solid-solid pairs ignored (a body may touch itself)."""
    n = len(cloth_m)
    faces = np.concatenate([np.asarray(cloth_faces), np.asarray(solid_faces) + n]).astype(np.int32)
    edges = np.unique(np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1), axis=0)
    mesh = ipctk.CollisionMesh(stacked(cloth_m, solid_m), np.asfortranarray(edges, dtype=np.int32),
                               np.asfortranarray(faces))
    mesh.can_collide = ipctk.make_static_obstacle_filter(n)
    return mesh


def cloth_crosses(cloth_m: np.ndarray, cloth_faces: np.ndarray, solid_m: np.ndarray, solid_faces: np.ndarray) -> bool:
    """True when a cloth edge passes through a solid or cloth triangle, or a solid edge through a cloth triangle."""
    mesh = cloth_solid_mesh(cloth_m, cloth_faces, solid_m, solid_faces)
    return bool(ipctk.has_intersections(mesh, stacked(cloth_m, solid_m)))
