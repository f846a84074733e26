"""``pattern.dxf`` (ezdxf): one block per panel in panel-local millimetres, inserted at its place on the layout.
Layers: CUT (the outline, one closed LWPOLYLINE, curves flattened to under 0.05 mm), GRAIN (the grain line and its
arrowheads), NOTCH, FOLD (dashed) and LABEL (TEXT). ``$INSUNITS`` = 4 (millimetres)."""

from __future__ import annotations

import re
from pathlib import Path

import ezdxf
from ezdxf.enums import TextEntityAlignment

from pipeline.pattern.export.sheet import Sheet

LAYERS = {"CUT": 7, "GRAIN": 5, "NOTCH": 1, "FOLD": 8, "LABEL": 3}
"""Layer name: AutoCAD colour index."""
BLOCK_PREFIX = "PANEL_"


def block_name(panel_name: str) -> str:
    """A DXF-safe block name for a panel (DXF forbids <>/\\":;?*|=` and a few others in table names)."""
    return BLOCK_PREFIX + re.sub(r"[^A-Za-z0-9_\-]", "_", panel_name)


def sheet_dxf(sheet: Sheet) -> ezdxf.document.Drawing:
    doc = ezdxf.new("R2010", setup=True, units=ezdxf.units.MM)
    for name, colour in LAYERS.items():
        attribs = {"color": colour}
        if name == "FOLD":
            attribs["linetype"] = "DASHED"
        doc.layers.add(name, **attribs)
    msp = doc.modelspace()
    used: set[str] = set()
    for panel in sheet.panels:
        name = block_name(panel.name)
        suffix = 1
        while name in used:  # two names that sanitise alike
            suffix += 1
            name = f"{block_name(panel.name)}_{suffix}"
        used.add(name)
        block = doc.blocks.new(name=name)
        block.add_lwpolyline([tuple(p) for p in panel.outline_mm()], close=True, dxfattribs={"layer": "CUT"})
        for layer, segments in (("GRAIN", panel.grain_lines_mm()), ("NOTCH", panel.notches_mm),
                                ("FOLD", panel.folds_mm)):
            for a, b in segments:
                block.add_line(tuple(a), tuple(b), dxfattribs={"layer": layer})
        for label in panel.labels:
            block.add_text(label.text, height=label.height_mm, dxfattribs={"layer": "LABEL"}).set_placement(
                tuple(label.at_mm), align=TextEntityAlignment.MIDDLE_CENTER)
        msp.add_blockref(name, tuple(panel.offset_mm), dxfattribs={"layer": "0"})
    a, b = sheet.scale_bar_mm
    msp.add_line(tuple(a), tuple(b), dxfattribs={"layer": "LABEL"})
    msp.add_text("100 mm", height=5.0, dxfattribs={"layer": "LABEL"}).set_placement(
        ((a[0] + b[0]) / 2, a[1] + 7.0), align=TextEntityAlignment.MIDDLE_CENTER)
    return doc


def write_pattern_dxf(sheet: Sheet, path: str | Path) -> Path:
    path = Path(path)
    sheet_dxf(sheet).saveas(path)
    return path
