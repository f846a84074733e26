"""A piece of cloth for the engine: where it starts in 3D and the flat rest shape it was cut from.

The solver measures stretch and bending against 2D rest coordinates (pattern space, metres). A sewn garment brings
its panels' own coordinates; a garment that comes only as a 3D surface is given each triangle's own isometric
flattening, with the fabric's warp (the grain, V) along the world's up axis as far as the triangle allows, so a
hanging garment has its warp vertical as a cut one would.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

UP = np.array([0.0, 1.0, 0.0])
FORWARD = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class ClothPiece:
    vertices_m: np.ndarray
    """[N, 3] start positions."""
    faces: np.ndarray
    """[T, 3] triangles over ``vertices_m``."""
    rest_uv_m: np.ndarray
    """[K, 2] flat rest coordinates; U along the weft, V along the warp."""
    rest_faces: np.ndarray
    """[T, 3] the same triangles over ``rest_uv_m``, counter-clockwise in UV."""
    stretch_scale: np.ndarray | None = None
    """[T] multiple of the fabric's stretch stiffness per triangle (an interfaced waistband's), or None: 1."""
    contact_radius_m: np.ndarray | None = None
    """[N] how far each vertex is kept from the collider, or None: the schedule's one radius."""
    bend_scale: np.ndarray | None = None
    """[T] multiple of the fabric's bending stiffness per triangle, or None: 1. A bending edge takes the smaller of
    its two triangles' multiples: a pressed crease (a lapel's roll line, a collar's fold) holds the angle it was
    pressed to, where the solver's flat rest shape would spring it open."""


def _frames(normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-triangle (u, v) axes in its plane: v is up projected on the plane (forward where the plane is level)."""
    ref = np.where((np.abs(normals @ UP) > 0.9)[:, None], FORWARD, UP)
    v = ref - (ref * normals).sum(1, keepdims=True) * normals
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    u = np.cross(v, normals)  # u x v = n keeps the flattened triangle counter-clockwise
    return u, v


def piece_from_surface(vertices_m: np.ndarray, faces: np.ndarray, rest_scale: float = 1.0) -> ClothPiece:
    """Rest shape = the surface itself, each triangle flattened on its own and scaled by ``rest_scale``."""
    vertices_m = np.asarray(vertices_m, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    tri = vertices_m[faces]
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    normals = cross / np.maximum(np.linalg.norm(cross, axis=1, keepdims=True), 1e-18)
    u, v = _frames(normals)
    local = tri - tri[:, :1]
    uv = np.stack([(local * u[:, None]).sum(2), (local * v[:, None]).sum(2)], axis=2) * rest_scale
    return ClothPiece(vertices_m, faces, uv.reshape(-1, 2), np.arange(3 * len(faces)).reshape(-1, 3))


def piece_from_corners(vertices_m: np.ndarray, faces: np.ndarray, face_uv_m: np.ndarray) -> ClothPiece:
    """Rest shape = pattern coordinates per face corner ([T, 3, 2]; a seam vertex has one per side)."""
    faces = np.asarray(faces, dtype=np.int64)
    tri = np.array(face_uv_m, dtype=np.float64)
    e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    # a mirrored panel (clockwise in UV) has the same metric: mirror its U rather than reorder its corners
    tri[e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0] < 0, :, 0] *= -1.0
    return ClothPiece(np.asarray(vertices_m, dtype=np.float64), faces, tri.reshape(-1, 2),
                      np.arange(3 * len(faces)).reshape(-1, 3))


def piece_from_panels(vertices_m: np.ndarray, faces: np.ndarray, uv_m: np.ndarray) -> ClothPiece:
    """Rest shape = the panels' own 2D coordinates, one per vertex."""
    return piece_from_corners(vertices_m, faces, np.asarray(uv_m, dtype=np.float64)[np.asarray(faces)])
