"""Isotropic remeshing that keeps the garment's openings (the reference's one Botsch-Kobbelt pass, part-way).

gpytoolbox's Botsch-Kobbelt remesher holds boundary vertices fixed and never splits boundary edges, so openings
survive exactly but would keep their old, coarser edges beside a finer interior. Boundary edges are therefore split
at their midpoints first (the new points lie on the old boundary polyline, so the opening's shape is unchanged).
"""

from __future__ import annotations

from collections.abc import Mapping

import gpytoolbox
import numpy as np

from pipeline.deform.topology import boundary_loops_of


def mean_edge_length(verts: np.ndarray, faces: np.ndarray) -> float:
    """Mean length of the unique edges of ``verts`` ``[V, 3]``, ``faces`` ``[F, 3]`` (mesh units)."""
    half = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    edges = np.unique(np.sort(half, axis=1), axis=0)
    return float(np.linalg.norm(verts[edges[:, 0]] - verts[edges[:, 1]], axis=1).mean())


def split_boundary_edges(
    verts: np.ndarray, faces: np.ndarray, max_edge_len: float
) -> tuple[np.ndarray, np.ndarray]:
    """Split every boundary edge longer than ``max_edge_len`` at its midpoint, splitting its face in two.

    Repeats until no boundary edge is too long. Returns new ``verts`` ``[V', 3]`` and ``faces`` ``[F', 3]``;
    the original vertices keep their indices.
    """
    verts = np.asarray(verts, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    while True:
        loops = boundary_loops_of(faces)
        long_edges: dict[tuple[int, int], int] = {}
        new_points: list[np.ndarray] = []
        for loop in loops:
            nxt = np.roll(loop, -1)
            length = np.linalg.norm(verts[loop] - verts[nxt], axis=1)
            for a, b in zip(loop[length > max_edge_len], nxt[length > max_edge_len]):
                long_edges[(int(a), int(b))] = len(verts) + len(new_points)
                new_points.append(0.5 * (verts[a] + verts[b]))
        if not long_edges:
            return verts, faces
        verts = np.concatenate([verts, np.asarray(new_points)])
        faces = _split_faces(faces, long_edges)


def _split_faces(faces: np.ndarray, midpoint_of: Mapping[tuple[int, int], int]) -> np.ndarray:
    """Replace each face holding a split boundary half-edge ``(a, b) -> m`` by ``(a, m, c), (m, b, c)``."""
    out: list[list[int]] = []
    for face in faces.tolist():
        pending = [face]
        done: list[list[int]] = []
        while pending:
            tri = pending.pop()
            for k in range(3):
                a, b, c = tri[k], tri[(k + 1) % 3], tri[(k + 2) % 3]
                m = midpoint_of.get((a, b))
                if m is not None:
                    pending += [[a, m, c], [m, b, c]]
                    break
            else:
                done.append(tri)
        out += done
    return np.asarray(out, dtype=np.int64)


def remesh_keep_openings(
    verts: np.ndarray, faces: np.ndarray, target_edge_len: float, iterations: int = 10
) -> tuple[np.ndarray, np.ndarray]:
    """Isotropic remesh of an open mesh to ``target_edge_len``; every opening keeps its vertices and shape.

    Args:
        verts: ``[V, 3]`` positions.
        faces: ``[F, 3]`` triangles.
        target_edge_len: wanted edge length (same units as ``verts``).
        iterations: Botsch-Kobbelt passes (split, collapse, flip, smooth, project back).

    Returns:
        ``verts`` ``[V', 3]`` and ``faces`` ``[F', 3]``; the boundary loops are those of the input, with boundary edges
        split down to about ``target_edge_len``.
    """
    if not target_edge_len > 0:
        raise ValueError(f"target_edge_len: expected a positive length, got {target_edge_len}")
    split_v, split_f = split_boundary_edges(verts, faces, 1.5 * target_edge_len)
    out_v, out_f = gpytoolbox.remesh_botsch(
        np.ascontiguousarray(split_v), np.ascontiguousarray(split_f.astype(np.int32)), iterations, target_edge_len, True
    )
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
    new_loops = boundary_loops_of(new_faces)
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
