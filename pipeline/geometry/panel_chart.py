"""Pattern coordinates at points on a sewn garment: where a print sits on the cloth it was cut from.

A sewn template carries, per face corner, the pattern's own coordinates in metres (``template.panels.npz``,
grain along v). A print laid in those coordinates follows each panel's grain and breaks at the seams, as a
printed fabric does once cut and sewn; the cylindrical chart wraps one print round the whole garment instead.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree

CANDIDATE_FACES = 8
"""Nearest face centroids tried per point (a point lies on, or within a millimetre of, one of them)."""
ON_FACE_M = 2.0e-6
"""A point this close to its nearest-centroid triangle lies on it (a rendered pixel's rest point, interpolated in
float32, is within ~0.1 um of its triangle): another candidate can then be as near only within microns of a shared
edge. At 0.1 mm, 1.8% of a pleated skirt's pixels took a neighbour across a seam or fold instead."""
CHUNK_POINTS = 131072
"""Points projected at once: bounds the [chunk, candidates, 3, 3] work arrays to ~300 MB."""
NO_WRAP_M = 1.0e3
"""The panel chart does not wrap: a period is kept as asked, and cell hashes never repeat round it."""


@dataclass(frozen=True)
class SewnButtons:
    """The pattern's buttons: ``panel [B]`` (index), ``uv_m [B, 2]`` (centre, pattern metres), ``radius_m [B]``."""

    panel: np.ndarray
    uv_m: np.ndarray
    radius_m: np.ndarray


@dataclass(frozen=True)
class PanelChart:
    """``uv(points)``: pattern metres at surface points, by projection onto the nearest template triangle."""

    vertices_m: np.ndarray
    faces: np.ndarray
    face_uv_m: np.ndarray
    """``[F, 3, 2]`` pattern coordinates of each face corner."""
    face_panel: np.ndarray | None = None
    """``[F]`` the panel each face was cut from (with ``buttons``: which panel's buttons a point may be on)."""
    buttons: SewnButtons | None = None
    """Where the pattern sews its buttons, or None."""
    _tree: cKDTree = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.face_uv_m.shape != (len(self.faces), 3, 2):
            raise ValueError(f"face_uv_m: expected [{len(self.faces)}, 3, 2], got {list(self.face_uv_m.shape)}")
        object.__setattr__(self, "_tree", cKDTree(self.vertices_m[self.faces].mean(axis=1)))

    @property
    def circumference_m(self) -> float:
        return NO_WRAP_M

    def snap_period(self, period_m: float) -> float:
        return period_m

    def button_rim_distance_m(self, points: np.ndarray) -> np.ndarray:
        """``[N]`` distance (pattern metres) from each point to the rim of the nearest button sewn on its own panel:
        negative on the button, +inf where the point's panel has none (or the chart knows no buttons)."""
        out = np.full(len(points), np.inf)
        if self.buttons is None or self.face_panel is None or len(self.buttons.panel) == 0:
            return out
        face, uv = self.project(points)
        panel = self.face_panel[face]
        for b in range(len(self.buttons.panel)):
            on = panel == self.buttons.panel[b]
            if on.any():
                rim = np.linalg.norm(uv[on] - self.buttons.uv_m[b], axis=1) - self.buttons.radius_m[b]
                out[on] = np.minimum(out[on], rim)
        return out

    def uv(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``u`` across the grain and ``v`` along it, metres, for ``points [N, 3]``."""
        _, uv = self.project(points)
        return uv[:, 0], uv[:, 1]

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(``[N]`` index of the nearest template face, ``[N, 2]`` pattern metres there) for ``points [N, 3]``."""
        points = np.asarray(points, dtype=np.float64)
        face = np.empty(len(points), dtype=np.int64)
        out = np.empty((len(points), 2))
        for start in range(0, len(points), CHUNK_POINTS):
            chunk = points[start:start + CHUNK_POINTS]
            face[start:start + len(chunk)], out[start:start + len(chunk)] = self._project_chunk(chunk)
        return face, out

    def _project_chunk(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        # Most queries are rendered pixels' rest points, which lie on a template triangle, nearly always the one
        # with the nearest centroid: settle those on that one triangle, and search the candidates for the rest.
        _, nearest = self._tree.query(points, k=1)
        tri = self.vertices_m[self.faces[nearest]]  # [N, 3, 3]
        bary = _clamped_barycentric(points, tri)
        on_face = np.linalg.norm(np.einsum("nc,ncd->nd", bary, tri) - points, axis=-1) < ON_FACE_M
        face = nearest.copy()
        uv = np.einsum("nc,ncd->nd", bary, self.face_uv_m[nearest])
        rest = ~on_face
        if rest.any():
            face[rest], uv[rest] = self._search_candidates(points[rest])
        return face, uv

    def _search_candidates(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        k = min(CANDIDATE_FACES, len(self.faces))
        _, candidates = self._tree.query(points, k=k)
        candidates = candidates.reshape(len(points), k)
        tri = self.vertices_m[self.faces[candidates]]  # [N, k, 3, 3]
        bary = _clamped_barycentric(points[:, None, :], tri)  # [N, k, 3]
        closest = np.einsum("nkc,nkcd->nkd", bary, tri)
        best = np.argmin(np.linalg.norm(closest - points[:, None, :], axis=-1), axis=1)
        rows = np.arange(len(points))
        face = candidates[rows, best]
        return face, np.einsum("nc,ncd->nd", bary[rows, best], self.face_uv_m[face])


def _clamped_barycentric(p: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Barycentric coordinates of each point's projection on each triangle's plane, clipped into the triangle
    (near enough to the closest point for choosing among a few candidates and for a print's coordinates)."""
    a, b, c = tri[..., 0, :], tri[..., 1, :], tri[..., 2, :]
    e0, e1, d = b - a, c - a, p - a
    d00, d01, d11 = (e0 * e0).sum(-1), (e0 * e1).sum(-1), (e1 * e1).sum(-1)
    d20, d21 = (d * e0).sum(-1), (d * e1).sum(-1)
    denom = np.maximum(d00 * d11 - d01 * d01, 1e-30)
    w1 = (d11 * d20 - d01 * d21) / denom
    w2 = (d00 * d21 - d01 * d20) / denom
    bary = np.clip(np.stack([1.0 - w1 - w2, w1, w2], axis=-1), 0.0, None)
    return bary / np.maximum(bary.sum(-1, keepdims=True), 1e-12)


def load_panel_chart(path, vertices_m: np.ndarray, faces: np.ndarray) -> PanelChart | None:
    """The chart of a sewn template from its ``template.panels.npz``, or None (a job folder from before every
    garment was sewn has none, or the file is for another mesh)."""
    from pathlib import Path

    path = Path(path)
    if not path.is_file():
        return None
    with np.load(path) as data:
        face_uv_m = data["face_uv_m"].astype(np.float64)
        if face_uv_m.shape != (len(faces), 3, 2):
            return None
        face_panel = data["face_panel"].astype(np.int64) if "face_panel" in data else None
        buttons = (SewnButtons(data["button_panel"].astype(np.int64), data["button_uv_m"].astype(np.float64),
                               data["button_radius_m"].astype(np.float64)) if "button_panel" in data else None)
    return PanelChart(np.asarray(vertices_m, np.float64), np.asarray(faces, np.int64), face_uv_m, face_panel, buttons)
