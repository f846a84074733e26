"""Horizontal cross-sections of a mesh: the loops a tape measure would wrap (used for body measurements)."""

from __future__ import annotations

import numpy as np
import trimesh
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import ConvexHull


def section_components(vertices: np.ndarray, faces: np.ndarray, height_m: float) -> list[np.ndarray]:
    """Points [K, 2] (x, z) of each connected piece of the mesh's section by the plane y = ``height_m``."""
    segments = trimesh.intersections.mesh_plane(
        trimesh.Trimesh(vertices, faces, process=False), plane_normal=[0, 1, 0], plane_origin=[0, height_m, 0]
    )
    if len(segments) == 0:
        return []
    ends = segments[:, :, [0, 2]].reshape(-1, 2)
    # Segment ends that meet share a point up to round-off; snap them to a 1e-7 m grid to join the pieces.
    keys = np.round(ends / 1e-7).astype(np.int64)
    _, point_id = np.unique(keys, axis=0, return_inverse=True)
    point_id = point_id.reshape(-1, 2)
    n = int(point_id.max()) + 1
    graph = coo_matrix((np.ones(len(point_id)), (point_id[:, 0], point_id[:, 1])), shape=(n, n))
    _, label = connected_components(graph, directed=False)
    seg_label = label[point_id[:, 0]]
    return [segments[seg_label == c][:, :, [0, 2]].reshape(-1, 2) for c in np.unique(seg_label)]


def tape_length_m(points_xz: np.ndarray) -> float:
    """Length of a tape wrapped around ``points_xz`` [K, 2]: the perimeter of their convex hull."""
    if len(points_xz) < 3:
        return 0.0
    hull = points_xz[ConvexHull(points_xz).vertices]
    return float(np.linalg.norm(hull - np.roll(hull, 1, axis=0), axis=1).sum())


def central_component(components: list[np.ndarray], center_x: float = 0.0) -> np.ndarray | None:
    """The section piece that the vertical body axis passes through (or, failing that, the closest to it)."""
    if not components:
        return None
    def miss(points: np.ndarray) -> float:
        lo, hi = points[:, 0].min(), points[:, 0].max()
        return 0.0 if lo <= center_x <= hi else min(abs(lo - center_x), abs(hi - center_x))
    return min(components, key=lambda p: (miss(p), -len(p)))


def torso_girth_m(vertices: np.ndarray, faces: np.ndarray, height_m: float) -> float:
    """Tape girth of the piece of the section at ``height_m`` around the body's midline (arms excluded)."""
    piece = central_component(section_components(vertices, faces, height_m))
    return 0.0 if piece is None else tape_length_m(piece)


def count_pieces(vertices: np.ndarray, faces: np.ndarray, height_m: float, max_abs_x_m: float) -> int:
    """How many section pieces at ``height_m`` lie (by centroid) within |x| <= ``max_abs_x_m``."""
    return sum(
        1 for p in section_components(vertices, faces, height_m) if abs(p[:, 0].mean()) <= max_abs_x_m
    )
