"""Seam allowance: how much cloth each outline edge gets outside its stitch line, and the cut line that results.

The panels' outlines are stitch lines (the net pattern the garment is sewn on). A pattern maker cuts the cloth a
seam allowance further out: ``SEAM_ALLOWANCE_MM`` on every seam and on openings finished with a facing or binding
(necklines, armholes, a front edge), ``HEM_ALLOWANCE_MM`` on the edges turned up as a hem (a garment's hem, the
trouser legs' and the sleeves' ends, a patch pocket's mouth). The cut line offsets each edge outward by its own
allowance; at a corner the two offset edges meet where their lines cross (a mitred corner, as a pattern maker
extends the seam line to the hem line), clipped square to the corner's bisector when that point lies far out
(acute corners, such as a collar's points).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from pipeline.pattern.model import Pattern, PatternPanel

SEAM_ALLOWANCE_MM = 10.0
HEM_ALLOWANCE_MM = 25.0
NEAR_TOLERANCE_MM = 0.01
"""An offset point nearer its edge than the allowance by more than this is dropped (it lies in a cusp)."""
JOIN_STEP_MM = 0.5
"""Spacing of the points a round join is drawn with."""
MITRE_LIMIT = 4.0
"""A corner's mitre point further than this many allowances from the corner is clipped at that distance."""


def is_hem(panel: PatternPanel, edge: int, sewn: set[tuple[str, int]]) -> bool:
    """Whether outline edge ``edge`` of ``panel`` is turned up as a hem: an opening (no stitch closes it) that is the
    garment's hem, a trouser leg's end, a sleeve's end, or a sewn-on pocket's mouth: the single open edge of its
    label (a patch pocket's top, each of a pouch pocket's two hand openings; a flap's open sides and bottom are
    not turned up)."""
    if (panel.name, edge) in sewn:
        return False
    label = panel.edges[edge].label
    if label == "hem" or label.startswith("leg_"):
        return True
    if label.startswith("arm_") and panel.placement.kind == "limb":
        return True
    same_label = [i for i in range(len(panel.edges)) if (panel.name, i) not in sewn and panel.edges[i].label == label]
    return label.startswith("pocket_") and panel.placement.kind == "on" and same_label == [edge]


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
    offset = _without_loops(_without_reversals(polyline, polyline + distance_mm * right))
    # what is left of a cusp lies nearer the edge than the allowance: cut is never made inside it
    far = _distance_to_polyline(offset, polyline) >= distance_mm - NEAR_TOLERANCE_MM
    return offset[far] if far.sum() >= 2 else offset[[0, -1]]


def _distance_to_polyline(points: np.ndarray, polyline: np.ndarray) -> np.ndarray:
    """[n] distance of each point to the open polyline."""
    a, b = polyline[:-1], polyline[1:]
    ab = b - a
    t = np.einsum("pkd,kd->pk", points[:, None] - a[None], ab) / np.maximum((ab * ab).sum(axis=1), 1e-12)
    nearest = a[None] + np.clip(t, 0.0, 1.0)[..., None] * ab[None]
    return np.linalg.norm(points[:, None] - nearest, axis=2).min(axis=1)


def _without_reversals(polyline: np.ndarray, offset: np.ndarray) -> np.ndarray:
    """The offset less its stretches that run against the edge: where the edge curves tighter than the allowance on
    the outside (a back neckline leaving the shoulder), the offset doubles back in a cusp that no cut follows."""
    ahead = (np.diff(offset, axis=0) * np.diff(polyline, axis=0)).sum(axis=1) > 0
    keep = np.ones(len(offset), dtype=bool)
    keep[1:] &= ahead
    keep[:-1] &= ahead
    return offset[keep] if keep.sum() >= 2 else offset[[0, -1]]


def _without_loops(poly: np.ndarray) -> np.ndarray:
    """The open polyline with every loop it makes cut out at its crossing (the swallowtail an offset makes inside
    a tight curve)."""
    while len(poly) >= 4:
        a0, a1 = poly[:-1], poly[1:]
        hit = _crossings(a0, a1)
        if not hit.size:
            return poly
        i, j = hit[0]
        s, _ = _line_meet(a0[i], a1[i] - a0[i], a0[j], a1[j] - a0[j])
        poly = np.vstack([poly[: i + 1], a0[i] + s * (a1[i] - a0[i]), poly[j + 1:]])
    return poly


def _crossings(a0: np.ndarray, a1: np.ndarray) -> np.ndarray:
    """[k, 2] index pairs (i, j), i < j - 1, of segments a0[i] -> a1[i] and a0[j] -> a1[j] that properly cross,
    ordered by i then j."""
    def side(p, q, r):
        return np.sign((q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1]) - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0]))

    P0, P1, Q0, Q1 = a0[:, None], a1[:, None], a0[None], a1[None]
    cross = (side(P0, P1, Q0) * side(P0, P1, Q1) < 0) & (side(Q0, Q1, P0) * side(Q0, Q1, P1) < 0)
    return np.argwhere(np.triu(cross, k=2))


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
    # corner k joins the end of edge k - 1 and the start of edge k, through corner_points[k] (a mitre, or a clipped
    # mitre's two ends; none where the offsets cross or run straight on)
    corner_points: list[list[np.ndarray]] = [[] for _ in range(n)]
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
        if np.linalg.norm(point - corner) <= reach_mm:
            corner_points[k] = [point]
            continue
        # an acute corner: the mitre is clipped square to its bisector ``reach_mm`` out, so the cut line stays
        # at least the allowance from the corner (a bevel between the two ends would cut into it)
        out = (point - corner) / np.linalg.norm(point - corner)
        corner_points[k] = [p0 + (reach_mm - float((p0 - corner) @ out)) / float(d @ out) * d
                            for p0, d in ((prev[-1], d_in), (cur[0], d_out))]
    points: list[np.ndarray] = []
    for k, poly in enumerate(off):
        nxt = (k + 1) % n
        sources = (edges[k][1], edges[nxt][1])
        least_mm = min(allowances_mm[k], allowances_mm[nxt])
        legs = [poly[-1], *corner_points[nxt], off[nxt][0]]
        join = [poly[-1]]
        for a, b in zip(legs[:-1], legs[1:]):
            join += [*_leg(a, b, sources, least_mm), b]
        for p in (*poly, *join[:-1]):
            if not points or np.linalg.norm(p - points[-1]) > 1e-9:
                points.append(p)
    if len(points) > 1 and np.linalg.norm(points[0] - points[-1]) <= 1e-9:
        points.pop()
    return _without_straight_through(np.asarray(points))


def _leg(a: np.ndarray, b: np.ndarray, sources: tuple[np.ndarray, np.ndarray], least_mm: float) -> np.ndarray:
    """The points strictly between ``a`` and ``b`` (two points of a corner's join) that keep the straight leg at
    least ``least_mm`` from both edges at the corner: none where the leg already does (a mitre's legs, a corner run
    straight on); where an edge leaves its corner curving tighter than its allowance, the leg, sampled every
    ``JOIN_STEP_MM``, is pushed out to that distance from its nearest edge point (a round join there)."""
    steps = max(int(np.ceil(np.linalg.norm(b - a) / JOIN_STEP_MM)), 1)
    chord = a + np.linspace(0.0, 1.0, steps + 1)[1:-1, None] * (b - a)
    if not len(chord):
        return chord
    source = np.vstack(sources)
    if _distance_to_polyline(chord, sources[0]).min() >= least_mm - NEAR_TOLERANCE_MM and _distance_to_polyline(
            chord, sources[1]).min() >= least_mm - NEAR_TOLERANCE_MM:
        return np.zeros((0, 2))
    for _ in range(3):  # pushed off one edge's point, a chord point may come nearer the other edge: repeat
        gap = chord[:, None] - source[None]
        nearest = np.linalg.norm(gap, axis=2).argmin(axis=1)
        away = chord - source[nearest]
        dist = np.linalg.norm(away, axis=1)
        near = dist < least_mm
        chord[near] = source[nearest[near]] + least_mm * away[near] / np.maximum(dist[near], 1e-12)[:, None]
    return chord


def _without_straight_through(loop: np.ndarray) -> np.ndarray:
    """The closed polyline less the points it runs straight through (an offset straight edge's end before its
    mitre): a cutter gets one segment per straight run."""
    prev, nxt = np.roll(loop, 1, axis=0), np.roll(loop, -1, axis=0)
    a, b = loop - prev, nxt - loop
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    scale = np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1)
    straight = (np.abs(cross) <= 1e-9 * np.maximum(scale, 1e-12)) & ((a * b).sum(axis=1) > 0)
    return loop[~straight] if (~straight).sum() >= 3 else loop
