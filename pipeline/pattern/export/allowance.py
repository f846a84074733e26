"""Seam allowance: how much cloth each outline edge gets outside its stitch line, and the cut line that results.

The panels' outlines are stitch lines (the net pattern the garment is sewn on). A pattern maker cuts the cloth a
seam allowance further out: ``SEAM_ALLOWANCE_MM`` on every seam and on openings finished with a facing or binding
(necklines, armholes, a front edge), ``HEM_ALLOWANCE_MM`` on the edges turned up as a hem (a garment's hem, the
trouser legs' and the sleeves' ends, a patch pocket's mouth). The cut line offsets each edge outward by its own
allowance; at a corner the two offset edges meet where their lines cross (a mitred corner, as a pattern maker
extends the seam line to the hem line), cut back to a bevel when that point lies far out (acute corners).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from pipeline.pattern.model import Pattern, PatternPanel

SEAM_ALLOWANCE_MM = 10.0
HEM_ALLOWANCE_MM = 25.0
MITRE_LIMIT = 4.0
"""A corner's mitre point further than this many allowances from the corner is bevelled."""


def is_hem(panel: PatternPanel, edge: int, sewn: set[tuple[str, int]]) -> bool:
    """Whether outline edge ``edge`` of ``panel`` is turned up as a hem: an opening (no stitch closes it) that is the
    garment's hem, a trouser leg's end, a sleeve's end, or the single open edge (the mouth) of a sewn-on pocket."""
    if (panel.name, edge) in sewn:
        return False
    label = panel.edges[edge].label
    if label == "hem" or label.startswith("leg_"):
        return True
    if label.startswith("arm_") and panel.placement.kind == "limb":
        return True
    open_edges = [i for i in range(len(panel.edges)) if (panel.name, i) not in sewn]
    return label.startswith("pocket_") and panel.placement.kind == "on" and open_edges == [edge]


def seam_allowances_mm(pattern: Pattern) -> dict[str, tuple[float, ...]]:
    """{panel name: the allowance of each outline edge, mm}."""
    sewn = pattern.stitched_edges()
    return {p.name: tuple(HEM_ALLOWANCE_MM if is_hem(p, i, sewn) else SEAM_ALLOWANCE_MM for i in range(len(p.edges)))
            for p in pattern.panels}


def bezier_tangents(points: np.ndarray, t: np.ndarray) -> np.ndarray:
    """[len(t), 2] derivative of the Bezier with control polygon ``points`` ([2 | 3 | 4, 2]) at parameters ``t``."""
    p = np.asarray(points, dtype=np.float64)
    t = np.asarray(t, dtype=np.float64)[:, None]
    if len(p) == 2:
        return np.repeat((p[1] - p[0])[None], len(t), axis=0)
    if len(p) == 3:
        return 2 * (1 - t) * (p[1] - p[0]) + 2 * t * (p[2] - p[1])
    return 3 * (1 - t) ** 2 * (p[1] - p[0]) + 6 * (1 - t) * t * (p[2] - p[1]) + 3 * t**2 * (p[3] - p[2])


def offset_edge(points: np.ndarray, polyline: np.ndarray, distance_mm: float) -> np.ndarray:
    """The edge's points moved ``distance_mm`` to the right of its direction (outside a counter-clockwise outline),
    along the curve's own normal at each point.

    Args:
        points: [2 | 3 | 4, 2] the edge's Bezier control polygon (mm).
        polyline: [k, 2] the edge sampled at evenly spaced parameters t = 0 .. 1 (``PatternPanel.edge_polyline``).
        distance_mm: the allowance.
    """
    t = np.linspace(0.0, 1.0, len(polyline))
    tangent = bezier_tangents(points, t)
    norm = np.linalg.norm(tangent, axis=1, keepdims=True)
    # a cubic whose control point sits on its end has no direction there: take the chord's
    chord = (polyline[-1] - polyline[0]) / max(float(np.linalg.norm(polyline[-1] - polyline[0])), 1e-12)
    tangent = np.where(norm > 1e-9, tangent / np.maximum(norm, 1e-12), chord)
    right = np.stack([tangent[:, 1], -tangent[:, 0]], axis=1)
    return polyline + distance_mm * right


def _cross(a: np.ndarray, b: np.ndarray) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def _line_meet(p: np.ndarray, d: np.ndarray, q: np.ndarray, e: np.ndarray) -> tuple[float, float] | None:
    """Parameters (s, u) with p + s d = q + u e, None for parallel lines."""
    den = _cross(d, e)
    if abs(den) < 1e-12 * max(float(np.linalg.norm(d) * np.linalg.norm(e)), 1e-30):
        return None
    w = q - p
    return _cross(w, e) / den, _cross(w, d) / den


def _trim_overlap(a: np.ndarray, b: np.ndarray, corner: np.ndarray, reach_mm: float
                  ) -> tuple[np.ndarray, np.ndarray] | None:
    """Where the offset of an edge's end (``a``) crosses the offset of the next edge's start (``b``) at an inner
    corner: both cut back to the crossing point (the first from ``a``'s end and ``b``'s start). Only the points
    within ``reach_mm`` of the corner are searched. None if they do not cross."""
    # segment i of a runs a[i] -> a[i + 1]: searched while its corner-side end is within reach (likewise b's)
    near_a = np.linalg.norm(a[1:] - corner, axis=1) <= reach_mm
    near_b = np.linalg.norm(b[:-1] - corner, axis=1) <= reach_mm
    for i in range(len(a) - 2, -1, -1):
        if not near_a[i]:
            break
        for j in range(len(b) - 1):
            if not near_b[j]:
                break
            hit = _line_meet(a[i], a[i + 1] - a[i], b[j], b[j + 1] - b[j])
            if hit is not None and 0.0 <= hit[0] <= 1.0 and 0.0 <= hit[1] <= 1.0:
                point = a[i] + hit[0] * (a[i + 1] - a[i])
                return np.vstack([a[: i + 1], point]), np.vstack([point, b[j + 1:]])
    return None


def cut_line(edges: Sequence[tuple[np.ndarray, np.ndarray]], allowances_mm: Sequence[float]) -> np.ndarray:
    """The closed cut line round a counter-clockwise outline, each corner once.

    Args:
        edges: per outline edge, (Bezier control polygon [2 | 3 | 4, 2], polyline [k, 2] at evenly spaced t), mm.
        allowances_mm: per edge, how far outside its stitch line the cut runs.

    Returns:
        [m, 2] the cut line's points (mm), counter-clockwise.
    """
    off = [offset_edge(points, poly, d) for (points, poly), d in zip(edges, allowances_mm)]
    n = len(off)
    # corner k joins the end of edge k - 1 and the start of edge k
    for k in range(n):
        prev, cur = off[k - 1], off[k]
        corner = np.asarray(edges[k][0][0], dtype=np.float64)
        reach_mm = MITRE_LIMIT * max(allowances_mm[k - 1], allowances_mm[k])
        trimmed = _trim_overlap(prev, cur, corner, reach_mm)
        if trimmed is not None:
            off[k - 1], off[k] = trimmed
            continue
        d_in, d_out = prev[-1] - prev[-2], cur[1] - cur[0]
        meet = _line_meet(prev[-1], d_in, cur[0], d_out)
        if meet is None or meet[0] < 0 or meet[1] > 0:
            continue  # straight on (or a step between two allowances): the two ends are joined as they are
        point = prev[-1] + meet[0] * d_in
        if np.linalg.norm(point - corner) > reach_mm:
            continue  # bevel
        off[k - 1] = np.vstack([prev, point])
        off[k] = cur[1:] if np.allclose(point, cur[0]) else cur
    points = []
    for poly in off:
        for p in poly:
            if not points or np.linalg.norm(p - points[-1]) > 1e-9:
                points.append(p)
    if len(points) > 1 and np.linalg.norm(points[0] - points[-1]) <= 1e-9:
        points.pop()
    return np.asarray(points)
