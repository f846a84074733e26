"""Welding by position: UV seams split a garment's vertices, but a cloth is one sheet.

Exporters keep one UV per split vertex yet must hand simulators welded positions; the drape stage simulates the
welded sheet. Split copies of a vertex hold the very same coordinates, so a tight tolerance suffices.
"""

from __future__ import annotations

import numpy as np

WELD_TOLERANCE_M = 1e-7


def weld_index(vertices: np.ndarray, tolerance_m: float = WELD_TOLERANCE_M) -> tuple[np.ndarray, np.ndarray]:
    """For ``[V, 3]`` positions: ``first [U]`` (one representative vertex per distinct position) and
    ``inverse [V]`` (each vertex's welded index), so ``vertices[first][inverse]`` equals ``vertices``. Welded
    vertices keep the order of their first appearance: without seams, ``first`` is ``arange(V)``."""
    keys = np.round(np.asarray(vertices, dtype=np.float64) / tolerance_m).astype(np.int64)
    _, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    # np.unique sorts by position; renumber by first appearance so a mesh without seams keeps its vertex order.
    order = np.argsort(first)
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return first[order], rank[inverse.reshape(-1)]


def weld(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The mesh with vertices at the same position merged (``[U, 3]``, ``[F', 3]``); faces that collapse go."""
    first, inverse = weld_index(vertices)
    welded_faces = inverse[np.asarray(faces, dtype=np.int64)]
    keep = (
        (welded_faces[:, 0] != welded_faces[:, 1])
        & (welded_faces[:, 1] != welded_faces[:, 2])
        & (welded_faces[:, 0] != welded_faces[:, 2])
    )
    return np.asarray(vertices)[first], welded_faces[keep]
