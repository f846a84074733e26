"""The pattern as files: ``pattern.json`` (GarmentCode's specification layout), ``pattern.svg`` (true scale),
``pattern.dxf`` (CAD / cutting tools, mm) and ``pattern.pdf`` (printable, tiled on A4).

The template stage calls ``write_pattern_files``; each format also has its own writer for other callers.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from pipeline.pattern.export.dxf import write_pattern_dxf
from pipeline.pattern.export.garmentcode import PanelPoints, garmentcode_spec, rigid_frame, write_pattern_json
from pipeline.pattern.export.pdf import write_pattern_pdf
from pipeline.pattern.export.sheet import Sheet, layout_sheet
from pipeline.pattern.export.svg import write_pattern_svg
from pipeline.pattern.model import Pattern

PATTERN_FILES = ("pattern.json", "pattern.svg", "pattern.dxf", "pattern.pdf")

__all__ = ["PATTERN_FILES", "PanelPoints", "Sheet", "garmentcode_spec", "layout_sheet", "rigid_frame",
           "write_pattern_dxf", "write_pattern_files", "write_pattern_json", "write_pattern_pdf", "write_pattern_svg"]


def write_pattern_files(pattern: Pattern, folder: str | Path,
                        placements: Mapping[str, PanelPoints] | None = None) -> list[str]:
    """Write the four pattern files into ``folder`` (created if needed); returns their names in ``PATTERN_FILES``
    order.

    Args:
        pattern: the pattern to write.
        folder: where the files go.
        placements: optional {panel name: (uv_m [n, 2], xyz_m [n, 3])}, the placed panels' pattern points and
            where they sit in 3D; ``pattern.json`` gives those panels the rigid frame that fits them (the others are
            laid flat side by side). The SVG, DXF and PDF are always the flat layout.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    write_pattern_json(pattern, folder / "pattern.json", placements)
    sheet = layout_sheet(pattern)
    write_pattern_svg(sheet, folder / "pattern.svg")
    write_pattern_dxf(sheet, folder / "pattern.dxf")
    write_pattern_pdf(sheet, folder / "pattern.pdf")
    return list(PATTERN_FILES)
