"""Fitting: put the garment on a body and push it out with position-based dynamics (paper §3.5, after Müller 2007).

The garment is carried from the body it was made for to the target body by the body's own displacement at the
closest body point (anny shapes share one topology). Then PBD iterations alternate: vertices closer to the body
than the clearance are projected out along the body normal; edge-length and hinge-span constraints, stiff, pull the
garment back to the shape it had when placed. The result is an intersection-free start for the cloth simulation;
the garment's rest shape for the simulation stays the generated one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from pipeline.drape.checks import mesh_edges


@dataclass(frozen=True)
class FitConfig:
    clearance_m: float = 3e-3
    """Gap left between garment and body after the push-out (as the sewing leaves a template at rest)."""
    iterations: int = 60
    stretch_stiffness: float = 0.9
    """PBD stiffness of edge lengths in (0, 1]: high, to keep the generated shape."""
    bend_stiffness: float = 0.5
    """PBD stiffness of the span across each interior edge's two opposite vertices."""


def interior_hinges(faces: np.ndarray) -> np.ndarray:
    """Edges shared by exactly two triangles, as [H, 4] (a, b, c, d): edge a-b, c opposite in one face, d in the other."""
    faces = np.asarray(faces, dtype=np.int64)
    corner_edges = np.concatenate([faces[:, [1, 2]], faces[:, [2, 0]], faces[:, [0, 1]]])
    opposite = np.concatenate([faces[:, 0], faces[:, 1], faces[:, 2]])
    key = np.sort(corner_edges, axis=1)
    order = np.lexsort((key[:, 1], key[:, 0]))
    key, corner_edges, opposite = key[order], corner_edges[order], opposite[order]
    _, start, count = np.unique(key, axis=0, return_index=True, return_counts=True)
    # an edge in more than two faces (non-manifold) gets no hinge: its bending is ill-defined
    first = start[count == 2]
    return np.stack([corner_edges[first, 0], corner_edges[first, 1], opposite[first], opposite[first + 1]], axis=1)


def transfer_to_body(garment_m: np.ndarray, source_body_m: np.ndarray, target_body_m: np.ndarray, body_faces) -> np.ndarray:
    """Move each garment vertex by the body displacement at its closest point on the source body (same topology)."""
    source = trimesh.Trimesh(source_body_m, body_faces, process=False)
    closest, _, tri_id = trimesh.proximity.closest_point(source, garment_m)
    bary = trimesh.triangles.points_to_barycentric(source.triangles[tri_id], closest)
    moved = np.asarray(target_body_m)[np.asarray(body_faces)[tri_id]] - np.asarray(source_body_m)[np.asarray(body_faces)[tri_id]]
    return garment_m + np.einsum("vk,vkc->vc", bary, moved)


def _project_distance(x: np.ndarray, pairs: np.ndarray, rest_len: np.ndarray, stiffness: float) -> np.ndarray:
    """One Jacobi sweep of distance constraints, averaged per vertex so it stays stable for any valence."""
    d = x[pairs[:, 1]] - x[pairs[:, 0]]
    length = np.maximum(np.linalg.norm(d, axis=1), 1e-12)
    corr = (0.5 * stiffness * (length - rest_len) / length)[:, None] * d
    delta = np.zeros_like(x)
    count = np.zeros(len(x))
    np.add.at(delta, pairs[:, 0], corr)
    np.add.at(delta, pairs[:, 1], -corr)
    np.add.at(count, pairs.ravel(), 1.0)
    return x + delta / np.maximum(count, 1.0)[:, None]


def _push_out(x: np.ndarray, body: trimesh.Trimesh, clearance_m: float) -> tuple[np.ndarray, int]:
    """Project vertices inside the body or within the clearance onto the clearance shell; returns (x, how many)."""
    closest, _, tri_id = trimesh.proximity.closest_point(body, x)
    normal = body.face_normals[tri_id]
    signed = ((x - closest) * normal).sum(1)
    bad = signed < clearance_m
    x = x.copy()
    x[bad] = closest[bad] + clearance_m * normal[bad]
    return x, int(bad.sum())


def pbd_fit(garment_m: np.ndarray, faces: np.ndarray, body_m: np.ndarray, body_faces: np.ndarray, config: FitConfig) -> tuple[np.ndarray, int]:
    """Push the garment out of the body keeping its shape.

    Returns positions [N, 3] and how many vertices the final push-out still had to move (0 when PBD converged).
    """
    body = trimesh.Trimesh(body_m, body_faces, process=False)
    if body.volume < 0:  # PBD needs outward normals
        body = trimesh.Trimesh(body_m, np.asarray(body_faces)[:, ::-1], process=False)
    edges = mesh_edges(faces)
    hinges = interior_hinges(faces)
    spans = hinges[:, 2:4]
    x = np.asarray(garment_m, dtype=np.float64).copy()
    edge_len = np.linalg.norm(x[edges[:, 1]] - x[edges[:, 0]], axis=1)
    span_len = np.linalg.norm(x[spans[:, 1]] - x[spans[:, 0]], axis=1)
    remaining = len(x)
    for _ in range(config.iterations):
        x, remaining = _push_out(x, body, config.clearance_m)
        if remaining == 0:
            break
        x = _project_distance(x, edges, edge_len, config.stretch_stiffness)
        x = _project_distance(x, spans, span_len, config.bend_stiffness)
    # the shape constraints may have pulled vertices back in: always end on a push-out
    if remaining:
        x, remaining = _push_out(x, body, config.clearance_m)
    return x, remaining
