"""``pattern.dxf`` (ezdxf): one block per panel in panel-local millimetres, inserted at its place on the layout.
``$INSUNITS`` = 4 (millimetres). Layers:

- CUT: the cut line, the seam allowance outside the stitch line (one closed LWPOLYLINE, dashed);
- SEAM: the stitch line, the panel's outline (one closed LWPOLYLINE, curves flattened to under 0.05 mm);
- GRAIN: the grain line and its arrowheads; NOTCH: the matching notches;
- FOLD: pleat fold lines (dashed), placement lines and the arrows from one to the other;
- BUTTON: a CIRCLE per button and an open LWPOLYLINE per buttonhole (its slit and the bars across its ends);
- POCKET: an open LWPOLYLINE per pocket placement line (the stitch chain a pocket is sewn along);
- LABEL: every TEXT (panel names, seam and notch labels, openings, button counts, pocket names, the legend).
"""

from __future__ import annotations

import re
from pathlib import Path

import ezdxf
from ezdxf.enums import TextEntityAlignment

from pipeline.pattern.export.sheet import Label, Sheet

LAYERS = {"CUT": 7, "SEAM": 7, "GRAIN": 5, "NOTCH": 1, "FOLD": 8, "BUTTON": 6, "POCKET": 3, "LABEL": 3}
"""Layer name: AutoCAD colour index."""
DASHED_LAYERS = ("CUT", "FOLD")
BLOCK_PREFIX = "PANEL_"


def block_name(panel_name: str) -> str:
    """A DXF-safe block name for a panel (DXF forbids <>/\\":;?*|=` and a few others in table names)."""
    return BLOCK_PREFIX + re.sub(r"[^A-Za-z0-9_\-]", "_", panel_name)


def _add_text(space, label: Label, offset=(0.0, 0.0)) -> None:
    align = TextEntityAlignment.MIDDLE_LEFT if label.anchor == "start" else TextEntityAlignment.MIDDLE_CENTER
    text = space.add_text(label.text, height=label.height_mm, rotation=label.angle_deg, dxfattribs={"layer": "LABEL"})
    text.set_placement((label.at_mm[0] + offset[0], label.at_mm[1] + offset[1]), align=align)


def sheet_dxf(sheet: Sheet) -> ezdxf.document.Drawing:
    doc = ezdxf.new("R2010", setup=True, units=ezdxf.units.MM)
    for name, colour in LAYERS.items():
        attribs = {"color": colour}
        if name in DASHED_LAYERS:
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
        block.add_lwpolyline([tuple(p) for p in panel.cut_mm], close=True, dxfattribs={"layer": "CUT"})
        block.add_lwpolyline([tuple(p) for p in panel.outline_mm()], close=True, dxfattribs={"layer": "SEAM"})
        for layer, segments in (("GRAIN", panel.grain_lines_mm()), ("NOTCH", panel.notches_mm),
                                ("FOLD", panel.folds_mm)):
            for a, b in segments:
                block.add_line(tuple(a), tuple(b), dxfattribs={"layer": layer})
        # placement lines and arrows are solid on the dashed FOLD layer
        for a, b in (*panel.pleat_places_mm, *panel.pleat_arrows_mm):
            block.add_line(tuple(a), tuple(b), dxfattribs={"layer": "FOLD", "linetype": "CONTINUOUS"})
        for button in panel.buttons:
            block.add_circle(tuple(button.centre_mm), button.radius_mm, dxfattribs={"layer": "BUTTON"})
            block.add_lwpolyline([tuple(p) for p in button.hole_mm], dxfattribs={"layer": "BUTTON"})
        for pocket in panel.pockets:
            block.add_lwpolyline([tuple(p) for p in pocket.line_mm], dxfattribs={"layer": "POCKET"})
        for label in panel.labels:
            _add_text(block, label)
        msp.add_blockref(name, tuple(panel.offset_mm), dxfattribs={"layer": "0"})
    a, b = sheet.scale_bar_mm
    msp.add_line(tuple(a), tuple(b), dxfattribs={"layer": "LABEL"})
    msp.add_text("100 mm", height=5.0, dxfattribs={"layer": "LABEL"}).set_placement(
        ((a[0] + b[0]) / 2, a[1] + 7.0), align=TextEntityAlignment.MIDDLE_CENTER)
    for label in sheet.legend:
        _add_text(msp, label)
    return doc


def write_pattern_dxf(sheet: Sheet, path: str | Path) -> Path:
    """The sheet as DXF, the same bytes for the same sheet: ezdxf otherwise stamps each save with the time and fresh
    GUIDs, so a job's pattern.dxf would differ from the same garment's made by ``generate`` or sewn again (its
    option for fixed metadata is named for tests; what it fixes is only those stamps)."""
    path = Path(path)
    previous = ezdxf.options.write_fixed_meta_data_for_testing
    ezdxf.options.write_fixed_meta_data_for_testing = True
    try:
        doc = sheet_dxf(sheet)
        _fix_class_order(doc)
        doc.saveas(path)
    finally:
        ezdxf.options.write_fixed_meta_data_for_testing = previous
    return path


def _fix_class_order(doc: ezdxf.document.Drawing) -> None:
    """Register the CLASS entries the save would add, in name order: ezdxf adds one per entity type in use by
    iterating a set, so their order (LAYOUT before or after ACDBPLACEHOLDER) followed the process's string hashing
    and two processes wrote the same pattern in different bytes. The save registers nothing it already has."""
    doc.classes.add_required_classes(doc.dxfversion)
    doc.classes.classes = dict(sorted(doc.classes.classes.items()))
