"""Shared pattern-drafting helpers: outlines from corner lists, mirrored halves, edge lookups by label."""

from __future__ import annotations

from collections.abc import Sequence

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


def relabel(p: PatternPanel, mapping: dict[str, str]) -> PatternPanel:
    """The same panel with stitched edges' working labels replaced by opening labels (or emptied)."""
    from dataclasses import replace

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
