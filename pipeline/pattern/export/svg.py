"""``pattern.svg``: the flat layout at true scale (``width``/``height`` in mm and a viewBox in mm, so one user unit
is one millimetre). Cut lines keep their Bezier curves (SVG ``Q`` / ``C``); grain lines, notches and fold lines are
lines; every panel is a ``<g class="panel" data-name=...>``."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from pipeline.pattern.export.sheet import Sheet, SheetPanel

SVG_NS = "http://www.w3.org/2000/svg"
STYLE = """
path, line { vector-effect: non-scaling-stroke; }
.cut { fill: #f6e7ea; stroke: #333; stroke-width: 1.5; }
.grain line { stroke: #1f5f99; stroke-width: 1.2; }
.notch { stroke: #c0392b; stroke-width: 1.5; }
.fold { stroke: #555; stroke-width: 1.2; stroke-dasharray: 6 3; }
.scale line { stroke: #000; stroke-width: 1.5; }
text { font-family: sans-serif; fill: #222; }
text.stitch { fill: #c0392b; }
text.opening, text.fold { fill: #666; font-style: italic; }
"""
"""Strokes keep their width on screen (non-scaling, CSS px: about 0.3-0.4 mm printed at 1:1), so a whole garment's
layout shrunk into the page still shows its cut lines."""


def _fmt(value: float) -> str:
    return f"{value:.3f}".rstrip("0").rstrip(".") or "0"


class _Flip:
    """Sheet mm (Y up) to SVG user units (Y down)."""

    def __init__(self, height_mm: float) -> None:
        self.height_mm = height_mm

    def __call__(self, point: np.ndarray, offset: np.ndarray | None = None) -> tuple[str, str]:
        p = point if offset is None else point + offset
        return _fmt(float(p[0])), _fmt(self.height_mm - float(p[1]))


def panel_path_d(panel: SheetPanel, flip: _Flip) -> str:
    """The cut outline as SVG path data, curves kept as Beziers."""
    parts = ["M {} {}".format(*flip(panel.edges[0].points[0], panel.offset_mm))]
    for edge in panel.edges:
        pts = [" ".join(flip(p, panel.offset_mm)) for p in edge.points[1:]]
        command = {1: "L", 2: "Q", 3: "C"}[len(pts)]
        parts.append(f"{command} {' '.join(pts)}")
    parts.append("Z")
    return " ".join(parts)


def _line(parent: ET.Element, a: np.ndarray, b: np.ndarray, flip: _Flip, offset: np.ndarray | None,
          css: str | None = None) -> None:
    (x1, y1), (x2, y2) = flip(a, offset), flip(b, offset)
    attrs = {"x1": x1, "y1": y1, "x2": x2, "y2": y2}
    if css:
        attrs["class"] = css
    ET.SubElement(parent, "line", attrs)


def _text(parent: ET.Element, text: str, at: tuple[str, str], height_mm: float, css: str) -> None:
    node = ET.SubElement(parent, "text", {"x": at[0], "y": at[1], "font-size": _fmt(height_mm), "class": css,
                                          "text-anchor": "middle", "dominant-baseline": "middle"})
    node.text = text


def sheet_svg(sheet: Sheet) -> ET.Element:
    flip = _Flip(sheet.height_mm)
    root = ET.Element("svg", {
        "xmlns": SVG_NS, "version": "1.1",
        "width": f"{_fmt(sheet.width_mm)}mm", "height": f"{_fmt(sheet.height_mm)}mm",
        "viewBox": f"0 0 {_fmt(sheet.width_mm)} {_fmt(sheet.height_mm)}",
    })
    ET.SubElement(root, "title").text = f"{sheet.kind} sewing pattern (1 unit = 1 mm)"
    ET.SubElement(root, "style").text = STYLE
    for index, panel in enumerate(sheet.panels):
        group = ET.SubElement(root, "g", {"class": "panel", "id": f"panel-{index}", "data-name": panel.name})
        ET.SubElement(group, "path", {"class": "cut", "d": panel_path_d(panel, flip)})
        grain = ET.SubElement(group, "g", {"class": "grain"})
        for a, b in panel.grain_lines_mm():
            _line(grain, a, b, flip, panel.offset_mm)
        for a, b in panel.folds_mm:
            _line(group, a, b, flip, panel.offset_mm, "fold")
        for a, b in panel.notches_mm:
            _line(group, a, b, flip, panel.offset_mm, "notch")
        for label in panel.labels:
            _text(group, label.text, flip(label.at_mm, panel.offset_mm), label.height_mm, label.kind)
    scale = ET.SubElement(root, "g", {"class": "scale", "data-length-mm": _fmt(float(
        np.linalg.norm(sheet.scale_bar_mm[1] - sheet.scale_bar_mm[0])))})
    a, b = sheet.scale_bar_mm
    _line(scale, a, b, flip, None)
    for end in (a, b):
        _line(scale, end + np.array([0.0, -3.0]), end + np.array([0.0, 3.0]), flip, None)
    _text(scale, "100 mm", flip((a + b) / 2 + np.array([0.0, 7.0])), 5.0, "scale-label")
    return root


def write_pattern_svg(sheet: Sheet, path: str | Path) -> Path:
    path = Path(path)
    tree = ET.ElementTree(sheet_svg(sheet))
    ET.indent(tree)
    tree.write(path, encoding="utf-8", xml_declaration=True)
    return path
