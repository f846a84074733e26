"""Triangle quality: corner angles, edge-length spread, degenerate faces."""

from __future__ import annotations

import numpy as np

DEGENERATE_AREA_M2 = 1e-12
"""Faces with a smaller area (or a zero-length edge) count as degenerate."""


def corner_angles_deg(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Interior angles [F, 3] (degrees) at each face corner."""
    tri = np.asarray(vertices, dtype=np.float64)[np.asarray(faces)]
    angles = np.empty((len(tri), 3))
    for k in range(3):
        a = tri[:, (k + 1) % 3] - tri[:, k]
        b = tri[:, (k + 2) % 3] - tri[:, k]
        cos = np.einsum("ij,ij->i", a, b) / np.maximum(np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1), 1e-300)
        angles[:, k] = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
    return angles


def min_angle_deg(vertices: np.ndarray, faces: np.ndarray) -> float:
    """The smallest corner angle over the mesh (degrees)."""
    return float(corner_angles_deg(vertices, faces).min())


def unique_edge_lengths_m(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    faces = np.asarray(faces, dtype=np.int64)
    from pipeline.geometry.topology import unique_pairs

    edges = unique_pairs(np.sort(np.stack([faces, np.roll(faces, -1, axis=1)], -1).reshape(-1, 2), axis=1))
    return np.linalg.norm(vertices[edges[:, 0]] - vertices[edges[:, 1]], axis=1)


def edge_length_cv(vertices: np.ndarray, faces: np.ndarray) -> float:
    """Coefficient of variation (std / mean) of the mesh's edge lengths."""
    lengths = unique_edge_lengths_m(vertices, faces)
    return float(lengths.std() / lengths.mean())


def face_areas_m2(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    tri = np.asarray(vertices, dtype=np.float64)[np.asarray(faces)]
    return 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)


def degenerate_face_count(vertices: np.ndarray, faces: np.ndarray) -> int:
    """Faces with a repeated vertex index, or with (near) zero area."""
    faces = np.asarray(faces)
    repeated = (faces[:, 0] == faces[:, 1]) | (faces[:, 1] == faces[:, 2]) | (faces[:, 0] == faces[:, 2])
    return int(np.sum(repeated | (face_areas_m2(vertices, faces) < DEGENERATE_AREA_M2)))
