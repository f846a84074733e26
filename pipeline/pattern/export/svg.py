"""``pattern.svg``: the flat layout at true scale (``width``/``height`` in mm and a viewBox in mm, so one user unit
is one millimetre). Every panel is a ``<g class="panel" data-name=...>`` holding one group per layer, named as the
DXF's layers (``data-layer``: CUT, SEAM, GRAIN, NOTCH, FOLD, BUTTON, POCKET, LABEL; ``id`` ``panel-<i>-<LAYER>``).
The stitch line keeps its Bezier curves (SVG ``Q`` / ``C``); the cut line is the seam allowance's polyline."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from pipeline.pattern.export.sheet import Label, Sheet, SheetPanel

SVG_NS = "http://www.w3.org/2000/svg"
STYLE = """
path, line, circle, polyline, polygon { vector-effect: non-scaling-stroke; }
path.seam { fill: #f6e7ea; stroke: #333; stroke-width: 1.5; }
polygon.cut { fill: none; stroke: #333; stroke-width: 1; stroke-dasharray: 8 4; }
line.grain { stroke: #1f5f99; stroke-width: 1.2; }
line.notch { stroke: #c0392b; stroke-width: 1.5; }
line.fold { stroke: #555; stroke-width: 1.2; stroke-dasharray: 6 3; }
line.place, line.pleat-arrow { stroke: #555; stroke-width: 1.2; }
circle.button { fill: none; stroke: #6c3483; stroke-width: 1.2; }
polyline.buttonhole { fill: none; stroke: #6c3483; stroke-width: 1.5; }
polyline.pocket { fill: none; stroke: #117a65; stroke-width: 1.5; stroke-dasharray: 2 2; }
.scale line { stroke: #000; stroke-width: 1.5; }
text { font-family: sans-serif; fill: #222; stroke: none; }
text.stitch, text.notch { fill: #c0392b; }
text.opening, text.fold { fill: #666; font-style: italic; }
text.button { fill: #6c3483; }
text.pocket { fill: #117a65; }
"""
"""Strokes keep their width on screen (non-scaling, CSS px: about 0.3-0.4 mm printed at 1:1), so a whole garment's
layout shrunk into the page still shows its cut lines."""
LAYERS = ("CUT", "SEAM", "GRAIN", "NOTCH", "FOLD", "BUTTON", "POCKET", "LABEL")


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
    """The stitch line (outline) as SVG path data, curves kept as Beziers."""
    parts = ["M {} {}".format(*flip(panel.edges[0].points[0], panel.offset_mm))]
    for edge in panel.edges:
        pts = [" ".join(flip(p, panel.offset_mm)) for p in edge.points[1:]]
        command = {1: "L", 2: "Q", 3: "C"}[len(pts)]
        parts.append(f"{command} {' '.join(pts)}")
    parts.append("Z")
    return " ".join(parts)


def _points(points: np.ndarray, flip: _Flip, offset: np.ndarray) -> str:
    return " ".join(",".join(flip(p, offset)) for p in points)


def _line(parent: ET.Element, a: np.ndarray, b: np.ndarray, flip: _Flip, offset: np.ndarray | None,
          css: str | None = None) -> None:
    (x1, y1), (x2, y2) = flip(a, offset), flip(b, offset)
    attrs = {"x1": x1, "y1": y1, "x2": x2, "y2": y2}
    if css:
        attrs["class"] = css
    ET.SubElement(parent, "line", attrs)


def _text(parent: ET.Element, label: Label, flip: _Flip, offset: np.ndarray | None) -> None:
    x, y = flip(label.at_mm, offset)
    attrs = {"x": x, "y": y, "font-size": _fmt(label.height_mm), "class": label.kind,
             "text-anchor": "start" if label.anchor == "start" else "middle", "dominant-baseline": "middle"}
    if label.angle_deg:
        attrs["transform"] = f"rotate({_fmt(-label.angle_deg)} {x} {y})"  # SVG's y runs down
    ET.SubElement(parent, "text", attrs).text = label.text


def _panel_group(root: ET.Element, index: int, panel: SheetPanel, flip: _Flip) -> None:
    group = ET.SubElement(root, "g", {"class": "panel", "id": f"panel-{index}", "data-name": panel.name})
    layer = {name: ET.SubElement(group, "g", {"class": "layer", "data-layer": name, "id": f"panel-{index}-{name}"})
             for name in LAYERS}
    off = panel.offset_mm
    ET.SubElement(layer["CUT"], "polygon", {"class": "cut", "points": _points(panel.cut_mm, flip, off)})
    ET.SubElement(layer["SEAM"], "path", {"class": "seam", "d": panel_path_d(panel, flip)})
    for a, b in panel.grain_lines_mm():
        _line(layer["GRAIN"], a, b, flip, off, "grain")
    for a, b in panel.notches_mm:
        _line(layer["NOTCH"], a, b, flip, off, "notch")
    for css, segments in (("fold", panel.folds_mm), ("place", panel.pleat_places_mm),
                          ("pleat-arrow", panel.pleat_arrows_mm)):
        for a, b in segments:
            _line(layer["FOLD"], a, b, flip, off, css)
    for button in panel.buttons:
        cx, cy = flip(button.centre_mm, off)
        ET.SubElement(layer["BUTTON"], "circle", {"class": "button", "cx": cx, "cy": cy,
                                                  "r": _fmt(button.radius_mm), "data-name": button.name})
        ET.SubElement(layer["BUTTON"], "polyline", {"class": "buttonhole", "points": _points(button.hole_mm, flip, off),
                                                    "data-name": button.name})
    for pocket in panel.pockets:
        ET.SubElement(layer["POCKET"], "polyline", {"class": "pocket", "points": _points(pocket.line_mm, flip, off),
                                                    "data-name": pocket.name})
    for label in panel.labels:
        _text(layer["LABEL"], label, flip, off)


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
        _panel_group(root, index, panel, flip)
    scale = ET.SubElement(root, "g", {"class": "scale", "data-length-mm": _fmt(float(
        np.linalg.norm(sheet.scale_bar_mm[1] - sheet.scale_bar_mm[0])))})
    a, b = sheet.scale_bar_mm
    _line(scale, a, b, flip, None)
    for end in (a, b):
        _line(scale, end + np.array([0.0, -3.0]), end + np.array([0.0, 3.0]), flip, None)
    _text(scale, Label("100 mm", (a + b) / 2 + np.array([0.0, 7.0]), 5.0, "scale-label"), flip, None)
    legend = ET.SubElement(root, "g", {"class": "legend", "id": "legend"})
    for label in sheet.legend:
        _text(legend, label, flip, None)
    return root


def write_pattern_svg(sheet: Sheet, path: str | Path) -> Path:
    path = Path(path)
    tree = ET.ElementTree(sheet_svg(sheet))
    ET.indent(tree)
    tree.write(path, encoding="utf-8", xml_declaration=True)
    return path
