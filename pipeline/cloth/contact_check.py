"""Whether cloth crosses a solid (or itself): ipctk's intersection test, independent of the engine that moved it."""

from __future__ import annotations

import ipctk
import numpy as np


def bump_clearance_m(edge_len_m: float | np.ndarray, body_radius_m: float) -> float | np.ndarray:
    """How far cloth vertices must stay from a body so no convex bump of radius R rises between them through a
    triangle of edge L: the bump is L^2 / 8R high (plus a millimetre). The engine's contact is cloth vertex against
    body triangle, and the judges' checks test edges too."""
    return edge_len_m**2 / (8.0 * body_radius_m) + 1.0e-3


def ridge_clearance_m(edge_len_m: float | np.ndarray, turn_rad: float | np.ndarray) -> float | np.ndarray:
    """How far cloth vertices must stay from a polyhedral body so that a convex edge of it, whose two faces turn by
    ``turn_rad``, cannot rise between them through a cloth edge of length L that straddles it: (L / 2) sin(turn / 2)
    (plus a millimetre). Two vertices each at clearance r from one face, symmetric about the ridge, pass over its
    apex at r / cos(turn / 2) - (L / 2) tan(turn / 2) (the chord's height), which is positive iff r > (L / 2)
    sin(turn / 2). The body the engine and the judges see is a triangle mesh, so its sharpest places are such edges
    (a decimated foot's heel and sides turn by 80-110 degrees), where a smooth bump of a given radius
    (``bump_clearance_m``) says too little."""
    return 0.5 * edge_len_m * np.sin(0.5 * np.asarray(turn_rad)) + 1.0e-3


def ridge_turn_near(points_m: np.ndarray, reach_m: np.ndarray, body_m: np.ndarray, body_faces: np.ndarray,
                    spacing_m: float = 4.0e-3) -> np.ndarray:
    """[N] the largest turn (radians) of a convex edge of the body within ``reach_m`` [N] of each point [N, 3]
    (0 where none): the two faces' normals' angle, over the body's edges sampled every ``spacing_m``."""
    import trimesh
    from scipy.spatial import cKDTree

    body = trimesh.Trimesh(np.asarray(body_m, dtype=np.float64), np.asarray(body_faces), process=False)
    convex = body.face_adjacency_convex & (body.face_adjacency_angles > 0.0)
    edges, turn = body.face_adjacency_edges[convex], body.face_adjacency_angles[convex]
    a, b = body.vertices[edges[:, 0]], body.vertices[edges[:, 1]]
    count = np.maximum(2, np.ceil(np.linalg.norm(b - a, axis=1) / spacing_m).astype(np.int64) + 1)
    owner = np.repeat(np.arange(len(edges)), count)
    t = (np.arange(len(owner)) - np.repeat(np.cumsum(count) - count, count)) / np.repeat(count - 1, count)
    samples = a[owner] + t[:, None] * (b - a)[owner]
    found = cKDTree(samples).query_ball_point(np.asarray(points_m, dtype=np.float64),
                                              r=np.asarray(reach_m, dtype=np.float64) + 0.5 * spacing_m)
    return np.array([turn[owner[hits]].max() if hits else 0.0 for hits in found])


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
