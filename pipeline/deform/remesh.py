"""Isotropic remeshing that keeps the garment's openings (the reference's one Botsch-Kobbelt pass, part-way).

Botsch-Kobbelt passes (gpytoolbox) with the boundary held, so openings keep their exact polylines; the template
stage's angle repair then clears the few slivers the remesher leaves. Loops are relabelled afterwards by position.
"""

from __future__ import annotations

from collections.abc import Mapping

import gpytoolbox
import numpy as np

from pipeline.geometry import boundary_loops


def mean_edge_length(verts: np.ndarray, faces: np.ndarray) -> float:
    """Mean length of the unique edges of ``verts`` ``[V, 3]``, ``faces`` ``[F, 3]`` (mesh units)."""
    half = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    edges = np.unique(np.sort(half, axis=1), axis=0)
    return float(np.linalg.norm(verts[edges[:, 0]] - verts[edges[:, 1]], axis=1).mean())


class SurfaceProjector:
    """Closest points on a fixed triangle surface: repaired vertices stay on the shape being remeshed."""

    def __init__(self, verts: np.ndarray, faces: np.ndarray) -> None:
        self.verts = np.ascontiguousarray(verts, dtype=np.float64)
        self.faces = np.ascontiguousarray(faces, dtype=np.int64)
        self.tree = gpytoolbox.squared_distance_precompute(self.verts, self.faces)

    def __call__(self, points: np.ndarray) -> np.ndarray:
        """``[N, 3]`` closest surface points of ``points`` ``[N, 3]``."""
        _, index, bary = gpytoolbox.squared_distance(
            np.ascontiguousarray(points, dtype=np.float64), self.verts, self.faces, use_cpp=True, cpp_aabb=self.tree
        )
        return np.einsum("nk,nkd->nd", bary, self.verts[self.faces[index]])


def remesh_keep_openings(
    verts: np.ndarray, faces: np.ndarray, target_edge_len: float, iterations: int = 10, min_angle_deg: float = 15.0
) -> tuple[np.ndarray, np.ndarray]:
    """Isotropic remesh of an open mesh to ``target_edge_len``, boundary vertices held where they are.

    Holding the boundary keeps every opening's polyline (and perimeter) exactly. The template stage's remesher,
    which resamples the loops through a glued "pillow", was tried here first, but a deformed garment's folds cut
    the pillow apart unpredictably, and the check meant to catch that compared a sampled Chamfer distance with a
    quarter edge, below its own sampling noise: it rejected every result, so each remesh ran twice (about a fifth
    of the standard stage) for this same output.

    Args:
        verts: ``[V, 3]`` positions.
        faces: ``[F, 3]`` triangles.
        target_edge_len: wanted edge length (same units as ``verts``).
        iterations: Botsch-Kobbelt passes (split, collapse, flip, smooth, project back).
        min_angle_deg: the angle repair's bound for every corner.

    Returns:
        ``verts`` ``[V', 3]`` and ``faces`` ``[F', 3]`` with as many boundary loops as the input.
    """
    if not target_edge_len > 0:
        raise ValueError(f"target_edge_len: expected a positive length, got {target_edge_len}")
    verts = np.asarray(verts, np.float64)
    faces = np.asarray(faces, np.int64)
    out_v, out_f = gpytoolbox.remesh_botsch(
        np.ascontiguousarray(verts), np.ascontiguousarray(faces.astype(np.int32)), iterations, target_edge_len, True
    )
    return repair_angles(np.asarray(out_v, np.float64), np.asarray(out_f, np.int64), min_angle_deg,
                         SurfaceProjector(verts, faces))


def repair_angles(
    verts: np.ndarray, faces: np.ndarray, min_angle_deg: float, project: SurfaceProjector | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Flip, relax and collapse until every corner reaches ``min_angle_deg`` (the template stage's repair),
    keeping moved vertices on ``project``'s surface (default: the input's own). Vertex indices may change."""
    from pipeline.template.quality_fix import repair_small_angles

    project = SurfaceProjector(verts, faces) if project is None else project
    out_v, out_f = repair_small_angles(verts, faces, min_angle_deg, project)
    return np.asarray(out_v, dtype=np.float64), np.asarray(out_f, dtype=np.int64)


def transfer_loop_labels(
    old_verts: np.ndarray,
    old_loops: Mapping[str, np.ndarray],
    new_verts: np.ndarray,
    new_faces: np.ndarray,
) -> dict[str, np.ndarray]:
    """Name the boundary loops of a remeshed mesh after the labelled loops they came from.

    Each new loop takes the label of the old loop nearest to its vertices (mean distance); the remesher keeps
    boundary points on the old polylines, so the match is exact up to the new midpoints.

    Args:
        old_verts: ``[V, 3]`` positions before remeshing.
        old_loops: label -> ordered vertex indices into ``old_verts``.
        new_verts, new_faces: the remeshed mesh.

    Returns:
        label -> ordered vertex indices into ``new_verts``.

    Raises:
        ValueError: when the loop count changed or two new loops claim one label.
    """
    new_loops = boundary_loops(new_faces)
    if len(new_loops) != len(old_loops):
        raise ValueError(f"remeshing changed the opening count: {len(old_loops)} -> {len(new_loops)}")
    labels = list(old_loops)
    old_points = [old_verts[old_loops[label]] for label in labels]
    result: dict[str, np.ndarray] = {}
    for loop in new_loops:
        pts = new_verts[loop]
        cost = [np.linalg.norm(pts[:, None, :] - ref[None], axis=2).min(1).mean() for ref in old_points]
        label = labels[int(np.argmin(cost))]
        if label in result:
            raise ValueError(f"two remeshed openings both match {label!r}")
        result[label] = loop
    return result
