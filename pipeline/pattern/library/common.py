"""Shared pattern-drafting helpers: outlines from corner lists, mirrored halves, edge lookups by label."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from pipeline.pattern.model import EdgeRef, Fold, PanelEdge, PatternPanel, PatternStitch, Placement

FRONT_ARC = (np.pi, 0.0)
"""Torso arc of a whole front panel: its left end (pattern U min) on the body's right side (-X), its right end on
the left side (+X), through the front (+Z)."""
BACK_ARC = (0.0, -np.pi)
"""Whole back panel: pattern U min on the body's left side (+X), round the back to the right side."""


def panel(
    name: str,
    corners: Sequence[Sequence[float]],
    labels: Sequence[str],
    placement: Placement,
    controls: dict[int, tuple[tuple[float, float], ...]] | None = None,
    folds: Sequence[Fold] = (),
) -> PatternPanel:
    """A panel from its counter-clockwise corners; ``labels[i]`` names edge i (corner i -> i + 1), which is
    also how stitches find it."""
    corners_m = np.asarray(corners, dtype=np.float64)
    n = len(corners_m)
    if len(labels) != n:
        raise ValueError(f"panel {name}: {n} corners but {len(labels)} edge labels")
    controls = controls or {}
    edges = tuple(PanelEdge(i, (i + 1) % n, controls.get(i, ()), labels[i]) for i in range(n))
    out = PatternPanel(name, corners_m, edges, placement, tuple(folds))
    if out.area_m2() <= 0:
        raise ValueError(f"panel {name}: outline is not counter-clockwise")
    return out


def edge(p: PatternPanel, label: str) -> EdgeRef:
    hits = [i for i, e in enumerate(p.edges) if e.label == label]
    if len(hits) != 1:
        raise KeyError(f"panel {p.name}: {len(hits)} edges labelled {label!r}")
    return EdgeRef(p.name, hits[0])


def stitch(pa: PatternPanel, la: str, pb: PatternPanel, lb: str, reverse: bool = True,
           gather: float = 1.0) -> PatternStitch:
    return PatternStitch(edge(pa, la), edge(pb, lb), reverse, gather)


def bezier_split(p0, controls, p1, t: float) -> tuple[tuple, tuple[float, float], tuple]:
    """de Casteljau on a straight, quadratic or cubic edge: (controls of the part [0, t], the point at t,
    controls of the part [t, 1])."""
    pts = [np.asarray(p0, float)] + [np.asarray(x, float) for x in controls] + [np.asarray(p1, float)]
    head, tail = [pts[0]], [pts[-1]]
    while len(pts) > 1:
        pts = [(1 - t) * a + t * b for a, b in zip(pts[:-1], pts[1:])]
        head.append(pts[0])
        tail.append(pts[-1])
    return tuple(tuple(x) for x in head[1:-1]), tuple(head[-1]), tuple(tuple(x) for x in reversed(tail[1:-1]))


def split_at_u(p: PatternPanel, label: str, u_m: float) -> tuple[tuple, tuple[float, float], tuple]:
    """``bezier_split`` of the edge ``label`` where it reaches pattern U ``u_m`` (the edge's U must run
    monotonically, as a neckline's does from the side neck point to the centre front)."""
    e = p.edges[edge(p, label).edge]
    p0, p1 = p.corners_m[e.start], p.corners_m[e.end]
    falling = p0[0] > p1[0]
    lo, hi = 0.0, 1.0
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        u = bezier_split(p0, e.control_m, p1, mid)[1][0]
        lo, hi = (mid, hi) if (u > u_m) == falling else (lo, mid)
    return bezier_split(p0, e.control_m, p1, 0.5 * (lo + hi))


def split_straight_edge(p: PatternPanel, label: str, us_m: Sequence[float], labels: Sequence[str]) -> PatternPanel:
    """The panel with its straight edge ``label`` cut into ``len(us_m) + 1`` edges at the points where it reaches
    pattern U ``us_m`` (given in the edge's own direction), named ``labels`` in that order: one seam sewn to
    several edges (a dress skirt's top under a buttoned bodice's two fronts and placket)."""
    i = edge(p, label).edge
    e = p.edges[i]
    if e.control_m:
        raise ValueError(f"panel {p.name}: edge {label!r} is curved")
    a, b = p.corners_m[e.start], p.corners_m[e.end]
    cuts = [tuple(a + (u - a[0]) / (b[0] - a[0]) * (b - a)) for u in us_m]
    return with_edge_replaced(p, i, cuts, labels)


def with_edge_replaced(p: PatternPanel, index: int, corners_between: Sequence[Sequence[float]],
                       labels: Sequence[str]) -> PatternPanel:
    """The panel with outline edge ``index`` replaced by straight edges through ``corners_between`` (from its
    start to its end), labelled ``labels`` (one more than the corners); sites, buttons and scale kept."""
    if len(labels) != len(corners_between) + 1:
        raise ValueError(f"panel {p.name}: {len(corners_between)} corners need {len(corners_between) + 1} labels")
    corners, names, controls = [], [], {}
    for k, old in enumerate(p.edges):
        corners.append(tuple(p.corners_m[old.start]))
        if k == index:
            corners += [tuple(c) for c in corners_between]
            names += list(labels)
            continue
        if old.control_m:
            controls[len(names)] = old.control_m
        names.append(old.label)
    out = panel(p.name, corners, names, p.placement, controls, p.folds)
    return replace(out, sites=p.sites, buttons=p.buttons, mesh_scale=p.mesh_scale)


def relabel(p: PatternPanel, mapping: dict[str, str]) -> PatternPanel:
    """The same panel with stitched edges' working labels replaced by opening labels (or emptied)."""
    edges = tuple(replace(e, label=mapping.get(e.label, e.label)) for e in p.edges)
    return replace(p, edges=edges)


def mirrored(p: PatternPanel, name: str) -> PatternPanel:
    """The panel mirrored in U (outline reversed to stay counter-clockwise); edge labels keep their meaning."""
    n = len(p.corners_m)
    corners = [(-p.corners_m[(n - k) % n][0], p.corners_m[(n - k) % n][1]) for k in range(n)]
    # new edge k runs from old corner (n - k) to old corner (n - k - 1): the old edge (n - k - 1) reversed
    labels, controls = [], {}
    for k in range(n):
        old = p.edges[(n - k - 1) % n]
        labels.append(old.label)
        if old.control_m:
            controls[k] = tuple((-u, v) for u, v in reversed(old.control_m))
    return panel(name, corners, labels, p.placement, controls)
