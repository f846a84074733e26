"""Where a surface point sits on the garment: a cylindrical chart and the distances to its labelled openings."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree


LOOP_REACH_M = 0.25
"""Distances to openings beyond this are reported as infinite (no detail reaches that far)."""


@dataclass(frozen=True)
class GarmentFrame:
    """The garment's vertical axis, height range, reference radius and opening loops."""

    center_xz: tuple[float, float]
    y_min_m: float
    y_max_m: float
    radius_m: float
    """Median horizontal distance of the surface from the axis; arc length around it is the chart's u."""
    front_z_sign: float = 1.0
    loops: Mapping[str, np.ndarray] = field(default_factory=dict)
    """Opening label -> ``[K, 3]`` loop points (metres)."""
    _trees: dict = field(default_factory=dict, compare=False, repr=False)
    """Cache: label tuple -> KD-tree over the resampled loops (details query the same loops many times)."""

    @classmethod
    def from_mesh(cls, vertices_m: np.ndarray, openings: Mapping[str, np.ndarray]) -> "GarmentFrame":
        v = np.asarray(vertices_m, dtype=np.float64)
        center = np.median(v[:, [0, 2]], axis=0)
        radius = float(np.median(np.linalg.norm(v[:, [0, 2]] - center, axis=1)))
        loops = {label: v[np.asarray(ids, dtype=np.int64)] for label, ids in openings.items() if len(ids)}
        return cls((float(center[0]), float(center[1])), float(v[:, 1].min()), float(v[:, 1].max()),
                   max(radius, 0.02), 1.0, loops)

    @property
    def circumference_m(self) -> float:
        return 2.0 * np.pi * self.radius_m

    def uv(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Chart coordinates in metres: ``u`` arc length around the axis (0 at the front), ``v`` height."""
        dx = points[:, 0] - self.center_xz[0]
        dz = points[:, 2] - self.center_xz[1]
        theta = np.arctan2(dx, dz * self.front_z_sign)
        return theta * self.radius_m, points[:, 1]

    def theta(self, points: np.ndarray) -> np.ndarray:
        """Angle around the axis, 0 at the front (+Z), +pi/2 at the garment's left (+X)."""
        return np.arctan2(points[:, 0] - self.center_xz[0], (points[:, 2] - self.center_xz[1]) * self.front_z_sign)

    def snap_period(self, period_m: float) -> float:
        """The period nearest ``period_m`` that repeats a whole number of times around the chart (no seam)."""
        repeats = max(1, int(round(self.circumference_m / period_m)))
        return self.circumference_m / repeats

    def nearest_loop_points(self, points: np.ndarray, labels: tuple[str, ...]) -> np.ndarray | None:
        """``[N, 3]`` nearest point on the named opening loops, None when the garment has none of them."""
        chosen = [self.loops[label] for label in labels if label in self.loops]
        if not chosen:
            return None
        tree = self._trees.get(labels)
        if tree is None:
            tree = cKDTree(np.concatenate([_resample_loop(loop, 0.004) for loop in chosen]))
            self._trees[labels] = tree
        # Details reach at most ~0.15 m from an opening; farther points need no exact answer (and cost the most).
        dist, idx = tree.query(points, k=1, distance_upper_bound=LOOP_REACH_M)
        nearest = np.full((len(points), 3), np.inf)
        found = np.isfinite(dist)
        nearest[found] = tree.data[idx[found]]
        return nearest

    def loop_distance(self, points: np.ndarray, labels: tuple[str, ...]) -> np.ndarray:
        """``[N]`` distance in metres to the nearest of the named opening loops (inf when none exists)."""
        return Probe(self, points).loop_distance(labels)

    def loop_height(self, label: str) -> float | None:
        """Mean height of an opening loop, None when the garment has no such opening."""
        loop = self.loops.get(label)
        return None if loop is None else float(loop[:, 1].mean())


def _resample_loop(loop: np.ndarray, step_m: float) -> np.ndarray:
    """Points along the closed polyline ``loop`` at most ``step_m`` apart."""
    nxt = np.roll(loop, -1, axis=0)
    pieces = []
    for a, b in zip(loop, nxt):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / step_m)))
        t = np.arange(n)[:, None] / n
        pieces.append(a + t * (b - a))
    return np.concatenate(pieces)


class Probe:
    """Surface points being evaluated, with their nearest opening-loop points cached.

    ``shifted`` probes (the finite-difference stencil of the relief) share the cache: for offsets of a millimetre
    or two the nearest loop point does not change, so each stencil point costs no tree query.
    """

    def __init__(self, frame: GarmentFrame, points: np.ndarray, nearest: dict | None = None) -> None:
        self.frame = frame
        self.points = points
        self._nearest: dict = {} if nearest is None else nearest

    def shifted(self, delta: np.ndarray) -> "Probe":
        return Probe(self.frame, self.points + delta, self._nearest)

    def loop_distance(self, labels: tuple[str, ...]) -> np.ndarray:
        """``[N]`` distance in metres to the nearest of the named opening loops (inf when none exists)."""
        if labels not in self._nearest:
            self._nearest[labels] = self.frame.nearest_loop_points(self.points, labels)
        nearest = self._nearest[labels]
        if nearest is None:
            return np.full(len(self.points), np.inf)
        return np.linalg.norm(self.points - nearest, axis=1)
