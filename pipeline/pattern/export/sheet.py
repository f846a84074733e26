"""The flat cutting layout the SVG, DXF and PDF writers draw: every panel at true scale, in millimetres, with its
stitch line (the outline), its cut line a seam allowance outside it (``allowance``), grain line, matching notches,
pleat fold and placement lines with their arrows, button and buttonhole marks, pocket placement lines and labels,
laid out without overlap on a fabric-wide sheet, with a legend and a scale bar under the panels.

Sheet space: millimetres, X across the fabric (pattern U), Y up along the grain (pattern V), origin at the sheet's
bottom-left corner. Each panel keeps its own geometry in panel-local millimetres (its pattern coordinates x 1000)
plus an ``offset_mm`` that places it on the sheet, so a DXF block is the panel and its insert is the offset.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from pipeline.pattern.export.allowance import HEM_ALLOWANCE_MM, SEAM_ALLOWANCE_MM, cut_line, seam_allowances_mm
from pipeline.pattern.export.garmentcode import check_pattern
from pipeline.pattern.export.marks import buttonhole_length_m, pleat_lines_m
from pipeline.pattern.model import Pattern, PatternPanel, PatternStitch

MM_PER_M = 1000.0
FABRIC_WIDTH_MM = 1500.0
"""Rows of the layout wrap at a common fabric width (150 cm); a wider panel gets a row of its own."""
PANEL_GAP_MM = 30.0
SHEET_MARGIN_MM = 20.0
SCALE_BAND_MM = 40.0
"""Room under the panels for the 100 mm scale bar and the legend."""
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
NOTCH_TEXT_MM = 4.0
NOTCH_TEXT_SHIFT_MM = 8.0
"""A notch's label sits this far along its edge from the notch, towards the edge's middle."""
MARK_TEXT_MM = 4.0
LEGEND_TEXT_MM = 5.0
LEGEND_LINE_MM = 8.0
LEGEND_GAP_MM = 20.0
"""The legend starts this far right of the scale bar."""
TEXT_WIDTH_PER_MM = 0.55
"""Helvetica's mean character width per mm of text height (to keep the legend on the sheet)."""
PLEAT_ARROW_DOWN = 0.15
"""A pleat's arrow sits this share of the fold line's length below its top (pleats are laid from the waist)."""
BAR_TACK_MM = 2.0
"""Half the width of the bar across each end of a buttonhole."""
LEGEND = (
    f"Solid line: stitch line. Dashed line: cut line, seam allowance included: {SEAM_ALLOWANCE_MM:g} mm on seams, "
    f"necklines, armholes and front edges; {HEM_ALLOWANCE_MM:g} mm at hems (garment hem, leg and sleeve ends, pocket mouths).",
    "Notches S<k>.1 and S<k>.2: the same label on the two panels of seam S<k> meets when sewn. Grain arrow: along the warp.",
    "Pleats: crease on the dashed fold line, carry the crease along the arrow onto the solid placement line.",
    "Buttons: circle = button, barred line = buttonhole (button diameter + thickness). Pockets: sew along the "
    "pocket placement line.",
)



@dataclass(frozen=True)
class EdgePath:
    """One outline edge in panel-local mm: ``points`` are the Bezier's own points (2 straight, 3 quadratic, 4 cubic)."""

    points: np.ndarray
    polyline: np.ndarray
    """[k, 2] the edge flattened at evenly spaced Bezier parameters (start and end included)."""


@dataclass(frozen=True)
class Label:
    text: str
    at_mm: np.ndarray
    height_mm: float
    kind: str
    """``name`` (the panel's), ``stitch`` (S<k>: the edges sewn together share it), ``notch`` (S<k>.1 / S<k>.2),
    ``opening``, ``fold`` (the pleat's kind), ``button`` (the count), ``pocket`` (its name) or ``legend``."""
    angle_deg: float = 0.0
    """Counter-clockwise rotation of the text about ``at_mm``."""
    anchor: str = "middle"
    """``middle`` (centred on ``at_mm``) or ``start`` (its left end there)."""


@dataclass(frozen=True)
class ButtonMark:
    name: str
    """``<panel>:button<k>``."""
    centre_mm: np.ndarray
    radius_mm: float
    hole_mm: np.ndarray
    """[6, 2] the buttonhole as one open polyline: the bar across its start, the slit, the bar across its end."""


@dataclass(frozen=True)
class PocketMark:
    name: str
    """The sewn-on panel's name."""
    line_mm: np.ndarray
    """[k, 2] the stitch chain the pocket is sewn along (its corners, in the host's panel-local mm)."""


@dataclass(frozen=True)
class SheetPanel:
    name: str
    offset_mm: np.ndarray
    """Add to a panel-local point to get its sheet position."""
    edges: tuple[EdgePath, ...]
    cut_mm: np.ndarray
    """[m, 2] the closed cut line, the seam allowance outside the stitch line (each corner once)."""
    allowances_mm: tuple[float, ...]
    """Seam allowance of each outline edge (``allowance.seam_allowances_mm``)."""
    grain_mm: tuple[np.ndarray, np.ndarray]
    """The grain line's shaft, from its low-V end to its high-V end (the arrow points along +V)."""
    grain_heads_mm: tuple[tuple[np.ndarray, np.ndarray], ...]
    notches_mm: tuple[tuple[np.ndarray, np.ndarray], ...]
    folds_mm: tuple[tuple[np.ndarray, np.ndarray], ...]
    """Pleat fold (crease) lines."""
    pleat_places_mm: tuple[tuple[np.ndarray, np.ndarray], ...]
    """Pleat placement lines (where a crease is laid)."""
    pleat_arrows_mm: tuple[tuple[np.ndarray, np.ndarray], ...]
    """Each crease's arrow as segments: shaft (fold line -> placement line), then its two heads."""
    buttons: tuple[ButtonMark, ...]
    pockets: tuple[PocketMark, ...]
    labels: tuple[Label, ...]
    low_mm: np.ndarray
    high_mm: np.ndarray
    """Panel-local bounding box of the cut line (which holds the outline)."""

    def outline_mm(self) -> np.ndarray:
        """[m, 2] the closed stitch line (the outline), panel-local, each corner once."""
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
    legend: tuple[Label, ...] = ()
    """The legend's lines, beside the scale bar (sheet coordinates)."""

    def legend_box_mm(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(low, high) corners of the legend's text (widths estimated from ``TEXT_WIDTH_PER_MM``), None without one."""
        if not self.legend:
            return None
        lows = [label.at_mm - [0.0, label.height_mm / 2] for label in self.legend]
        highs = [label.at_mm + [label.height_mm * TEXT_WIDTH_PER_MM * len(label.text), label.height_mm / 2]
                 for label in self.legend]
        return np.min(lows, axis=0), np.max(highs, axis=0)


def layout_sheet(pattern: Pattern) -> Sheet:
    """Lay every panel of ``pattern`` flat (shelf packing in rows of ``FABRIC_WIDTH_MM``, tallest first)."""
    check_pattern(pattern)
    allowances = seam_allowances_mm(pattern)
    notch_labels = notch_names(pattern.stitches)
    local = [_local_panel(p, allowances[p.name], notch_labels) for p in pattern.panels]

    order = sorted(range(len(local)), key=lambda i: -(local[i].high_mm[1] - local[i].low_mm[1]))
    rows: list[list[int]] = []
    width = 0.0
    for i in order:
        w = local[i].high_mm[0] - local[i].low_mm[0]
        if rows and width + PANEL_GAP_MM + w <= FABRIC_WIDTH_MM:
            rows[-1].append(i)
            width += PANEL_GAP_MM + w
        else:
            rows.append([i])
            width = w
    extent = [local[i].high_mm - local[i].low_mm for i in range(len(local))]
    row_widths = [sum(extent[i][0] for i in row) + PANEL_GAP_MM * (len(row) - 1) for row in rows]
    row_heights = [max(extent[i][1] for i in row) for row in rows]
    legend_w = LEGEND_TEXT_MM * TEXT_WIDTH_PER_MM * max(len(line) for line in LEGEND)
    legend_x = SHEET_MARGIN_MM + SCALE_BAR_MM + LEGEND_GAP_MM
    sheet_w = max(max(row_widths, default=0.0) + 2 * SHEET_MARGIN_MM, legend_x + legend_w + SHEET_MARGIN_MM)
    sheet_h = sum(row_heights) + PANEL_GAP_MM * max(len(rows) - 1, 0) + 2 * SHEET_MARGIN_MM + SCALE_BAND_MM

    offsets: dict[int, np.ndarray] = {}
    top = sheet_h - SHEET_MARGIN_MM
    for row, row_h in zip(rows, row_heights):
        x = SHEET_MARGIN_MM
        for i in row:
            low, high = local[i].low_mm, local[i].high_mm
            # Row tops aligned: the panel's top-left corner of its box at (x, top).
            offsets[i] = np.array([x - low[0], top - high[1]])
            x += high[0] - low[0] + PANEL_GAP_MM
        top -= row_h + PANEL_GAP_MM
    bar_y = SHEET_MARGIN_MM + SCALE_BAND_MM / 2
    bar = (np.array([SHEET_MARGIN_MM, bar_y]), np.array([SHEET_MARGIN_MM + SCALE_BAR_MM, bar_y]))
    first_y = SHEET_MARGIN_MM + SCALE_BAND_MM - LEGEND_TEXT_MM
    legend = tuple(Label(line, np.array([legend_x, first_y - k * LEGEND_LINE_MM]), LEGEND_TEXT_MM, "legend",
                         anchor="start") for k, line in enumerate(LEGEND))
    panels = tuple(replace(local[i], offset_mm=offsets[i]) for i in range(len(local)))
    return Sheet(pattern.kind, panels, float(sheet_w), float(sheet_h), bar, legend)


def notch_names(stitches: tuple[PatternStitch, ...]) -> dict[tuple[str, int], tuple[str, str]]:
    """{(panel, edge): (label of the notch near the edge's start, near its end)} for every outline edge a stitch
    names: seam k's notches are ``S<k>.1`` where a's start is sewn and ``S<k>.2`` where its end is, so a notch
    meets its namesake on the other panel (b's end for a reversed stitch, its start otherwise)."""
    out: dict[tuple[str, int], tuple[str, str]] = {}
    for k, stitch in enumerate(stitches, start=1):
        first, second = f"S{k}.1", f"S{k}.2"
        if not stitch.a.line:
            out[(stitch.a.panel, stitch.a.edge)] = (first, second)
        if not stitch.b.line:
            out[(stitch.b.panel, stitch.b.edge)] = (second, first) if stitch.reverse else (first, second)
    return out


def arrow_heads(tip: np.ndarray, direction: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """The two strokes of an arrowhead at ``tip`` pointing along ``direction``."""
    d = direction / max(float(np.linalg.norm(direction)), 1e-12)
    side = np.array([-d[1], d[0]])
    return [(tip, tip - ARROW_MM * d + s * ARROW_MM * 0.4 * side) for s in (-1.0, 1.0)]


def _edge_paths(panel: PatternPanel) -> list[EdgePath]:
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
    return edges


def _grain(outline: np.ndarray, centroid: np.ndarray):
    low, high = outline.min(axis=0), outline.max(axis=0)
    shaft = _vertical_span(outline, centroid[0]) or (np.array([centroid[0], low[1]]),
                                                      np.array([centroid[0], high[1]]))
    length = shaft[1][1] - shaft[0][1]
    g0 = np.array([centroid[0], shaft[0][1] + GRAIN_TRIM * length])
    g1 = np.array([centroid[0], shaft[1][1] - GRAIN_TRIM * length])
    return (g0, g1), tuple(arrow_heads(g1, g1 - g0) + arrow_heads(g0, g0 - g1))


def _edge_marks(panel: PatternPanel, edges: list[EdgePath], notch_labels: dict[tuple[str, int], tuple[str, str]]):
    """Notches (with their labels) on stitched edges, the seam's S<k> or the opening's name at each edge's middle."""
    notches, labels = [], []
    for i, edge in enumerate(panel.edges):
        poly = edges[i].polyline
        total = float(np.linalg.norm(np.diff(poly, axis=0), axis=1).sum())
        mid, mid_tangent = _at_length(poly, total / 2)
        inward_mid = np.array([-mid_tangent[1], mid_tangent[0]])
        names = notch_labels.get((panel.name, i))
        if names is not None:
            inset = min(NOTCH_INSET_MM, total / 4)
            shift = min(NOTCH_TEXT_SHIFT_MM, total / 2 - inset)
            for s, towards_middle, text in zip((inset, total - inset), (shift, -shift), names):
                point, tangent = _at_length(poly, s)
                inward = np.array([-tangent[1], tangent[0]])  # outlines run counter-clockwise: inside is left
                notches.append((point, point + NOTCH_LEN_MM * inward))
                # the label beside its notch's tip, towards the edge's middle: clear of the next edge's notch
                at, at_tangent = _at_length(poly, s + towards_middle)
                labels.append(Label(text, at + NOTCH_LEN_MM * np.array([-at_tangent[1], at_tangent[0]]),
                                    NOTCH_TEXT_MM, "notch"))
            labels.append(Label(names[0].split(".")[0], mid + EDGE_TEXT_INSET_MM * inward_mid, EDGE_TEXT_MM, "stitch"))
        elif edge.label:
            labels.append(Label(edge.label, mid + EDGE_TEXT_INSET_MM * inward_mid, EDGE_TEXT_MM, "opening"))
    return notches, labels


def _pleat_marks(panel: PatternPanel, outline: np.ndarray):
    """Fold lines, placement lines, crease arrows and kind labels of the panel's pleats (``marks.pleat_lines_m``)."""
    folds, places, arrows, labels = [], [], [], []
    for fold in panel.folds:
        fold_us, place_us, moves = pleat_lines_m(fold)
        folds += [s for s in (_vertical_span(outline, u * MM_PER_M) for u in fold_us) if s is not None]
        places += [s for s in (_vertical_span(outline, u * MM_PER_M) for u in place_us) if s is not None]
        for u_from, u_to in moves:
            span = _vertical_span(outline, u_from * MM_PER_M)
            if span is None:
                continue
            y = span[1][1] - PLEAT_ARROW_DOWN * (span[1][1] - span[0][1])
            tail, tip = np.array([u_from * MM_PER_M, y]), np.array([u_to * MM_PER_M, y])
            arrows += [(tail, tip), *arrow_heads(tip, tip - tail)]
        span = _vertical_span(outline, (fold.u_from_m + fold.u_to_m) / 2 * MM_PER_M)
        if span is not None:
            labels.append(Label(fold.kind, (span[0] + span[1]) / 2, EDGE_TEXT_MM, "fold", angle_deg=90.0))
    return folds, places, arrows, labels


def _button_marks(panel: PatternPanel) -> tuple[list[ButtonMark], list[Label]]:
    """A circle per button, its buttonhole along the line of buttons (the placket's length), and one count label
    beside the row."""
    if not panel.buttons:
        return [], []
    centres = np.array([[b.u_m, b.v_m] for b in panel.buttons]) * MM_PER_M
    run = centres[-1] - centres[0] if len(centres) > 1 else np.array([0.0, 1.0])
    along = run / max(float(np.linalg.norm(run)), 1e-12) if np.linalg.norm(run) > 1e-9 else np.array([0.0, 1.0])
    across = np.array([-along[1], along[0]])
    marks = []
    for k, (button, c) in enumerate(zip(panel.buttons, centres)):
        half = 0.5 * buttonhole_length_m(button) * MM_PER_M
        a, b = c - half * along, c + half * along
        bar = BAR_TACK_MM * across
        hole = np.array([a - bar, a + bar, a, b, b + bar, b - bar])
        marks.append(ButtonMark(f"{panel.name}:button{k}", c, button.radius_m * MM_PER_M, hole))
    first = panel.buttons[0]
    text = (f"{len(panel.buttons)} buttons \u00d8{2 * first.radius_m * MM_PER_M:g} mm, {len(panel.buttons)} "
            f"buttonholes {buttonhole_length_m(first) * MM_PER_M:g} mm")
    # beside the row, clear of the button rims, reading along it
    at = centres.mean(axis=0) + (first.radius_m * MM_PER_M + BAR_TACK_MM + MARK_TEXT_MM) * across
    angle = math.degrees(math.atan2(along[1], along[0]))
    angle = angle + 180.0 if angle <= -90.0 else angle - 180.0 if angle > 90.0 else angle  # never upside down
    return marks, [Label(text, at, MARK_TEXT_MM, "button", angle_deg=angle)]


def _pocket_marks(panel: PatternPanel) -> tuple[list[PocketMark], list[Label]]:
    """Each sewn-on site's stitch chains (one placement line each: a pouch pocket's top and bottom seams are two),
    named at the middle of the region it covers."""
    marks, labels = [], []
    for site in panel.sites:
        corners = np.asarray(site.corners_m, dtype=np.float64) * MM_PER_M
        for chain in site.chains():
            marks.append(PocketMark(site.name, corners[chain[0]:chain[-1] + 2]))
        region = np.asarray(site.region_m, dtype=np.float64) * MM_PER_M
        labels.append(Label(site.name, _centroid(region), MARK_TEXT_MM, "pocket"))
    return marks, labels


def _local_panel(panel: PatternPanel, allowances_mm: tuple[float, ...],
                 notch_labels: dict[tuple[str, int], tuple[str, str]]) -> SheetPanel:
    edges = _edge_paths(panel)
    outline = np.concatenate([e.polyline[:-1] for e in edges])
    cut = cut_line([(e.points, e.polyline) for e in edges], allowances_mm)
    low, high = np.minimum(cut.min(axis=0), outline.min(axis=0)), np.maximum(cut.max(axis=0), outline.max(axis=0))
    centroid = _centroid(outline)
    grain, heads = _grain(outline, centroid)
    # The name sits beside the grain line (which runs through the centroid), not across it.
    name_at = centroid + np.array([NAME_TEXT_MM * (0.3 * len(panel.name) + 0.5), 0.0])
    notches, edge_labels = _edge_marks(panel, edges, notch_labels)
    folds, places, arrows, fold_labels = _pleat_marks(panel, outline)
    buttons, button_labels = _button_marks(panel)
    pockets, pocket_labels = _pocket_marks(panel)
    labels = [Label(panel.name, name_at, NAME_TEXT_MM, "name"), *edge_labels, *fold_labels, *button_labels,
              *pocket_labels]
    return SheetPanel(panel.name, np.zeros(2), tuple(edges), cut, tuple(allowances_mm), grain, heads,
                      tuple(notches), tuple(folds), tuple(places), tuple(arrows), tuple(buttons), tuple(pockets),
                      tuple(labels), low, high)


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
