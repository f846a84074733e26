"""The flat cutting layout the SVG, DXF and PDF writers draw: every panel at true scale, in millimetres, with its
grain line, notches, fold lines and labels, laid out without overlap on a fabric-wide sheet.

Sheet space: millimetres, X across the fabric (pattern U), Y up along the grain (pattern V), origin at the sheet's
bottom-left corner. Each panel keeps its own geometry in panel-local millimetres (its pattern coordinates x 1000)
plus an ``offset_mm`` that places it on the sheet, so a DXF block is the panel and its insert is the offset.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pipeline.pattern.export.garmentcode import check_pattern
from pipeline.pattern.model import Pattern, PatternPanel

MM_PER_M = 1000.0
FABRIC_WIDTH_MM = 1500.0
"""Rows of the layout wrap at a common fabric width (150 cm); a wider panel gets a row of its own."""
PANEL_GAP_MM = 30.0
SHEET_MARGIN_MM = 20.0
SCALE_BAND_MM = 30.0
"""Room under the panels for the 100 mm scale bar."""
SCALE_BAR_MM = 100.0
FLATTEN_STEP_MM = 2.0
"""Curves become polylines of about this chord (the chord error stays under 0.05 mm for radii over 10 mm)."""
NOTCH_LEN_MM = 6.0
NOTCH_INSET_MM = 10.0
"""Notches sit this far in from each end of a stitched edge (at the corner itself they would lie on the next cut
line); matching edges of equal length get notches at matching places."""
GRAIN_TRIM = 0.15
"""The grain line spans the panel along V, less this share of its length at each end."""
ARROW_MM = 8.0
NAME_TEXT_MM = 12.0
EDGE_TEXT_MM = 6.0
EDGE_TEXT_INSET_MM = 9.0


@dataclass(frozen=True)
class EdgePath:
    """One outline edge in panel-local mm: ``points`` are the Bezier's own points (2 straight, 3 quadratic, 4 cubic)."""

    points: np.ndarray
    polyline: np.ndarray
    """[k, 2] the edge flattened (start and end included)."""


@dataclass(frozen=True)
class Label:
    text: str
    at_mm: np.ndarray
    height_mm: float
    kind: str
    """``name`` (the panel's), ``stitch`` (S<k>: the edges sewn together share it), ``opening`` or ``fold``."""


@dataclass(frozen=True)
class SheetPanel:
    name: str
    offset_mm: np.ndarray
    """Add to a panel-local point to get its sheet position."""
    edges: tuple[EdgePath, ...]
    grain_mm: tuple[np.ndarray, np.ndarray]
    """The grain line's shaft, from its low-V end to its high-V end (the arrow points along +V)."""
    grain_heads_mm: tuple[tuple[np.ndarray, np.ndarray], ...]
    notches_mm: tuple[tuple[np.ndarray, np.ndarray], ...]
    folds_mm: tuple[tuple[np.ndarray, np.ndarray], ...]
    labels: tuple[Label, ...]
    low_mm: np.ndarray
    high_mm: np.ndarray
    """Panel-local bounding box of the outline."""

    def outline_mm(self) -> np.ndarray:
        """[m, 2] the closed outline, panel-local, each corner once."""
        return np.concatenate([e.polyline[:-1] for e in self.edges])

    def grain_lines_mm(self) -> list[tuple[np.ndarray, np.ndarray]]:
        return [self.grain_mm, *self.grain_heads_mm]


@dataclass(frozen=True)
class Sheet:
    kind: str
    panels: tuple[SheetPanel, ...]
    width_mm: float
    height_mm: float
    scale_bar_mm: tuple[np.ndarray, np.ndarray]
    """A 100 mm bar in the band under the panels (sheet coordinates)."""


def layout_sheet(pattern: Pattern) -> Sheet:
    """Lay every panel of ``pattern`` flat (shelf packing in rows of ``FABRIC_WIDTH_MM``, tallest first)."""
    check_pattern(pattern)
    stitch_labels: dict[tuple[str, int], str] = {}
    for k, stitch in enumerate(pattern.stitches, start=1):
        for ref in (stitch.a, stitch.b):
            stitch_labels[(ref.panel, ref.edge)] = f"S{k}"
    local = [_local_panel(p, stitch_labels) for p in pattern.panels]

    order = sorted(range(len(local)), key=lambda i: -(local[i][1][1] - local[i][0][1]))
    rows: list[list[int]] = []
    width = 0.0
    for i in order:
        w = local[i][1][0] - local[i][0][0]
        if rows and width + PANEL_GAP_MM + w <= FABRIC_WIDTH_MM:
            rows[-1].append(i)
            width += PANEL_GAP_MM + w
        else:
            rows.append([i])
            width = w
    row_widths = [sum(local[i][1][0] - local[i][0][0] for i in row) + PANEL_GAP_MM * (len(row) - 1) for row in rows]
    row_heights = [max(local[i][1][1] - local[i][0][1] for i in row) for row in rows]
    sheet_w = max(row_widths, default=0.0) + 2 * SHEET_MARGIN_MM
    sheet_h = sum(row_heights) + PANEL_GAP_MM * max(len(rows) - 1, 0) + 2 * SHEET_MARGIN_MM + SCALE_BAND_MM

    offsets: dict[int, np.ndarray] = {}
    top = sheet_h - SHEET_MARGIN_MM
    for row, row_h in zip(rows, row_heights):
        x = SHEET_MARGIN_MM
        for i in row:
            low, high = local[i][0], local[i][1]
            # Row tops aligned: the panel's top-left corner of its box at (x, top).
            offsets[i] = np.array([x - low[0], top - high[1]])
            x += high[0] - low[0] + PANEL_GAP_MM
        top -= row_h + PANEL_GAP_MM
    bar_y = SHEET_MARGIN_MM + SCALE_BAND_MM / 2
    bar = (np.array([SHEET_MARGIN_MM, bar_y]), np.array([SHEET_MARGIN_MM + SCALE_BAR_MM, bar_y]))
    panels = tuple(_with_offset(local[i][2], offsets[i]) for i in range(len(local)))
    return Sheet(pattern.kind, panels, float(sheet_w), float(sheet_h), bar)


def _with_offset(panel: SheetPanel, offset: np.ndarray) -> SheetPanel:
    return SheetPanel(panel.name, offset, panel.edges, panel.grain_mm, panel.grain_heads_mm, panel.notches_mm,
                      panel.folds_mm, panel.labels, panel.low_mm, panel.high_mm)


def _local_panel(panel: PatternPanel, stitch_labels: dict[tuple[str, int], str]
                 ) -> tuple[np.ndarray, np.ndarray, SheetPanel]:
    corners = np.asarray(panel.corners_m, dtype=np.float64) * MM_PER_M
    edges = []
    for i, edge in enumerate(panel.edges):
        pts = np.array([corners[edge.start], *[np.asarray(c) * MM_PER_M for c in edge.control_m], corners[edge.end]])
        if edge.control_m:
            approx = panel.edge_length_m(i) * MM_PER_M
            poly = panel.edge_polyline(i, max(16, math.ceil(approx / FLATTEN_STEP_MM) + 1)) * MM_PER_M
        else:
            poly = pts.copy()
        edges.append(EdgePath(pts, poly))
    outline = np.concatenate([e.polyline[:-1] for e in edges])
    low, high = outline.min(axis=0), outline.max(axis=0)
    centroid = _centroid(outline)

    shaft = _vertical_span(outline, centroid[0]) or (np.array([centroid[0], low[1]]),
                                                      np.array([centroid[0], high[1]]))
    length = shaft[1][1] - shaft[0][1]
    g0 = np.array([centroid[0], shaft[0][1] + GRAIN_TRIM * length])
    g1 = np.array([centroid[0], shaft[1][1] - GRAIN_TRIM * length])
    heads = []
    for tip, back in ((g1, -1.0), (g0, 1.0)):
        for side in (-1.0, 1.0):
            heads.append((tip, tip + np.array([side * ARROW_MM * 0.4, back * ARROW_MM])))

    # The name sits beside the grain line (which runs through the centroid), not across it.
    name_at = centroid + np.array([NAME_TEXT_MM * (0.3 * len(panel.name) + 0.5), 0.0])
    notches, labels = [], [Label(panel.name, name_at, NAME_TEXT_MM, "name")]
    for i, edge in enumerate(panel.edges):
        poly = edges[i].polyline
        total = float(np.linalg.norm(np.diff(poly, axis=0), axis=1).sum())
        key = (panel.name, i)
        mid, mid_tangent = _at_length(poly, total / 2)
        inward_mid = np.array([-mid_tangent[1], mid_tangent[0]])
        if key in stitch_labels:
            inset = min(NOTCH_INSET_MM, total / 4)
            for s in (inset, total - inset):
                point, tangent = _at_length(poly, s)
                inward = np.array([-tangent[1], tangent[0]])  # outlines run counter-clockwise: inside is left
                notches.append((point, point + NOTCH_LEN_MM * inward))
            labels.append(Label(stitch_labels[key], mid + EDGE_TEXT_INSET_MM * inward_mid, EDGE_TEXT_MM, "stitch"))
        elif edge.label:
            labels.append(Label(edge.label, mid + EDGE_TEXT_INSET_MM * inward_mid, EDGE_TEXT_MM, "opening"))

    folds = []
    for fold in panel.folds:
        for u_m in (fold.u_from_m, fold.u_to_m):
            span = _vertical_span(outline, u_m * MM_PER_M)
            if span is not None:
                folds.append(span)
        span = _vertical_span(outline, (fold.u_from_m + fold.u_to_m) / 2 * MM_PER_M)
        if span is not None:
            labels.append(Label(fold.kind, (span[0] + span[1]) / 2, EDGE_TEXT_MM, "fold"))

    sheet_panel = SheetPanel(panel.name, np.zeros(2), tuple(edges), (g0, g1), tuple(heads), tuple(notches),
                             tuple(folds), tuple(labels), low, high)
    return low, high, sheet_panel


def _centroid(points: np.ndarray) -> np.ndarray:
    x, y = points[:, 0], points[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    area = cross.sum() / 2
    if abs(area) < 1e-12:
        return points.mean(axis=0)
    return np.array([((x + xn) * cross).sum(), ((y + yn) * cross).sum()]) / (6 * area)


def _vertical_span(outline: np.ndarray, x: float) -> tuple[np.ndarray, np.ndarray] | None:
    """The lowest and highest crossing of the closed outline with the vertical line at ``x`` (None if it misses)."""
    a, b = outline, np.roll(outline, -1, axis=0)
    crosses = (a[:, 0] - x) * (b[:, 0] - x) <= 0
    ys = []
    for p, q in zip(a[crosses], b[crosses]):
        if p[0] == q[0]:
            ys += [p[1], q[1]]
        else:
            ys.append(p[1] + (x - p[0]) / (q[0] - p[0]) * (q[1] - p[1]))
    if len(ys) < 2 or max(ys) - min(ys) <= 0:
        return None
    return np.array([x, min(ys)]), np.array([x, max(ys)])


def _at_length(poly: np.ndarray, s: float) -> tuple[np.ndarray, np.ndarray]:
    """Point at arc length ``s`` along ``poly`` and the unit tangent there."""
    seg = np.linalg.norm(np.diff(poly, axis=0), axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    k = int(np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(seg) - 1))
    t = 0.0 if seg[k] == 0 else (s - cum[k]) / seg[k]
    direction = poly[k + 1] - poly[k]
    norm = np.linalg.norm(direction)
    return poly[k] + t * direction, direction / norm if norm else np.array([1.0, 0.0])
