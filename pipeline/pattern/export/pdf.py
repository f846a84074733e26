"""``pattern.pdf`` (fpdf2): the flat layout at true scale, tiled over A4 pages to print at 100 % and tape together.

Page 1: the garment, a 100 mm test square to check the printer's scale, the legend (stitch and cut lines, the
seam allowances, notches, pleats, buttons, pockets), a map of the tiles and the panel list.
Then one page per tile that holds any of the layout (row by row from its top-left; empty tiles are not printed):
the tile's part of the layout inside a 10 mm margin, its border as the line to trim and butt against the
neighbours, corner cross marks, and its row/column.
"""

from __future__ import annotations

import math
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
from fpdf import FPDF

from pipeline.pattern.export.sheet import LEGEND, Label, Sheet, SheetPanel

A4_MM = (210.0, 297.0)
PAGE_MARGIN_MM = 10.0
TILE_MM = (A4_MM[0] - 2 * PAGE_MARGIN_MM, A4_MM[1] - 2 * PAGE_MARGIN_MM)
TEST_SQUARE_MM = 100.0
TEST_SQUARE_AT_MM = (20.0, 45.0)
CROSS_MM = 5.0
PT_PER_MM = 72.0 / 25.4


def tile_grid(sheet: Sheet) -> tuple[int, int]:
    """(rows, columns) of A4 tiles that cover the sheet."""
    return max(1, math.ceil(sheet.height_mm / TILE_MM[1])), max(1, math.ceil(sheet.width_mm / TILE_MM[0]))


def tile_box_mm(sheet: Sheet, row: int, col: int) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) corners of a tile in sheet mm (rows count down from the sheet's top)."""
    x0, y_top = col * TILE_MM[0], sheet.height_mm - row * TILE_MM[1]
    return np.array([x0, y_top - TILE_MM[1]]), np.array([x0 + TILE_MM[0], y_top])


def printed_tiles(sheet: Sheet) -> list[tuple[int, int]]:
    """(row, column) of every tile that a panel, the scale bar or the legend reaches, in print order."""
    rows, cols = tile_grid(sheet)
    boxes = [(p.low_mm + p.offset_mm, p.high_mm + p.offset_mm) for p in sheet.panels]
    bar = sheet.scale_bar_mm
    boxes.append((np.minimum(bar[0], bar[1]), np.maximum(bar[0], bar[1])))
    if sheet.legend_box_mm() is not None:
        boxes.append(sheet.legend_box_mm())
    tiles = []
    for r in range(rows):
        for c in range(cols):
            low, high = tile_box_mm(sheet, r, c)
            if any((b_low <= high).all() and (b_high >= low).all() for b_low, b_high in boxes):
                tiles.append((r, c))
    return tiles


def _latin1(text: str) -> str:
    """fpdf2's core fonts are Latin-1; anything else prints as '?'."""
    return text.encode("latin-1", "replace").decode("latin-1")


def _cover(pdf: FPDF, sheet: Sheet, rows: int, cols: int, pages: dict[tuple[int, int], int]) -> None:
    pdf.add_page()
    pdf.set_font("Helvetica", "B", 16)
    pdf.text(20, 20, _latin1(f"{sheet.kind} sewing pattern"))
    pdf.set_font("Helvetica", "", 10)
    pdf.text(20, 28, f"Layout {sheet.width_mm / 10:.1f} x {sheet.height_mm / 10:.1f} cm on {len(pages)} A4 pages "
                     f"({rows} rows x {cols} columns, empty tiles left out). Print at 100 % (actual size).")
    pdf.text(20, 34, "Trim each page on its grey border and butt the borders together; grain arrows run along "
                     "the warp.")
    x, y = TEST_SQUARE_AT_MM
    pdf.set_line_width(0.4)
    pdf.set_draw_color(0)
    pdf.rect(x, y, TEST_SQUARE_MM, TEST_SQUARE_MM)
    pdf.set_font("Helvetica", "", 11)
    pdf.text(x + 8, y + TEST_SQUARE_MM / 2, "Test square: 10 cm x 10 cm")
    pdf.set_font("Helvetica", "", 8)
    pdf.set_xy(20, 150)
    pdf.multi_cell(170, 3.6, _latin1("\n".join(LEGEND)))
    # Tile map, scaled to fit the rest of the page.
    map_x, map_y, map_w, map_h = 20.0, 185.0, 170.0, 75.0
    scale = min(map_w / (cols * TILE_MM[0]), map_h / (rows * TILE_MM[1]))  # the whole tile grid fits
    pdf.set_font("Helvetica", "", 8)
    pdf.text(map_x, map_y - 3, "Tile map (page numbers)")
    pdf.set_line_width(0.2)
    for panel in sheet.panels:
        outline = panel.outline_mm() + panel.offset_mm
        pdf.polygon([(map_x + p[0] * scale, map_y + (sheet.height_mm - p[1]) * scale) for p in outline])
    pdf.set_draw_color(150)
    for r in range(rows):
        for c in range(cols):
            tx, ty = map_x + c * TILE_MM[0] * scale, map_y + r * TILE_MM[1] * scale
            pdf.rect(tx, ty, TILE_MM[0] * scale, TILE_MM[1] * scale)
            pdf.text(tx + 1, ty + 3, str(pages[(r, c)]) if (r, c) in pages else "-")
    pdf.set_draw_color(0)
    pdf.set_font("Helvetica", "", 9)
    y_list = map_y + rows * TILE_MM[1] * scale + 8
    names = ", ".join(p.name for p in sheet.panels)
    pdf.set_xy(20, y_list)
    pdf.multi_cell(170, 5, _latin1(f"Panels ({len(sheet.panels)}): {names}"))


def _tile(pdf: FPDF, sheet: Sheet, row: int, col: int, rows: int, cols: int) -> None:
    pdf.add_page()
    tile_low, tile_high = tile_box_mm(sheet, row, col)
    x0, y_top = tile_low[0], tile_high[1]

    def page_xy(p: np.ndarray) -> tuple[float, float]:
        return PAGE_MARGIN_MM + float(p[0]) - x0, PAGE_MARGIN_MM + y_top - float(p[1])

    with pdf.rect_clip(PAGE_MARGIN_MM, PAGE_MARGIN_MM, TILE_MM[0], TILE_MM[1]):
        for panel in sheet.panels:
            low, high = panel.low_mm + panel.offset_mm, panel.high_mm + panel.offset_mm
            if (low > tile_high).any() or (high < tile_low).any():
                continue
            _draw_panel(pdf, panel, lambda p, off=panel.offset_mm: page_xy(p + off))
        if tile_low[1] <= sheet.scale_bar_mm[0][1] <= tile_high[1]:
            pdf.set_draw_color(0)
            pdf.line(*page_xy(sheet.scale_bar_mm[0]), *page_xy(sheet.scale_bar_mm[1]))
        for label in sheet.legend:
            _draw_label(pdf, label, page_xy)
    # Tile border (the trim line) and corner crosses, outside the clip so they always print.
    pdf.set_draw_color(160)
    pdf.set_line_width(0.2)
    pdf.rect(PAGE_MARGIN_MM, PAGE_MARGIN_MM, TILE_MM[0], TILE_MM[1])
    pdf.set_draw_color(0)
    for cx in (PAGE_MARGIN_MM, PAGE_MARGIN_MM + TILE_MM[0]):
        for cy in (PAGE_MARGIN_MM, PAGE_MARGIN_MM + TILE_MM[1]):
            pdf.line(cx - CROSS_MM, cy, cx + CROSS_MM, cy)
            pdf.line(cx, cy - CROSS_MM, cx, cy + CROSS_MM)
    pdf.set_font("Helvetica", "", 8)
    pdf.text(PAGE_MARGIN_MM + 7, 7, _latin1(f"{sheet.kind} - tile row {row + 1}/{rows}, column {col + 1}/{cols}"
                                            f" - page {pdf.page_no()}"))


def _draw_label(pdf: FPDF, label: Label, page_xy) -> None:
    pdf.set_font("Helvetica", "B" if label.kind == "name" else "", label.height_mm * PT_PER_MM)
    text = _latin1(label.text)
    x, y = page_xy(label.at_mm)
    dx = 0.0 if label.anchor == "start" else -pdf.get_string_width(text) / 2
    if not label.angle_deg:
        pdf.text(x + dx, y + label.height_mm * 0.35, text)
        return
    with pdf.rotation(label.angle_deg, x, y):
        pdf.text(x + dx, y + label.height_mm * 0.35, text)


def _draw_panel(pdf: FPDF, panel: SheetPanel, page_xy) -> None:
    """One panel's lines, marks and labels in page mm (``page_xy`` maps panel-local mm there)."""
    pdf.set_draw_color(0)
    pdf.set_line_width(0.3)
    pdf.set_dash_pattern(dash=3, gap=1.5)
    pdf.polygon([page_xy(p) for p in panel.cut_mm])
    pdf.set_dash_pattern()
    pdf.set_line_width(0.4)
    pdf.polygon([page_xy(p) for p in panel.outline_mm()])
    pdf.set_line_width(0.3)
    pdf.set_draw_color(31, 95, 153)
    for a, b in panel.grain_lines_mm():
        pdf.line(*page_xy(a), *page_xy(b))
    pdf.set_draw_color(192, 57, 43)
    for a, b in panel.notches_mm:
        pdf.line(*page_xy(a), *page_xy(b))
    pdf.set_draw_color(90)
    pdf.set_dash_pattern(dash=3, gap=1.5)
    for a, b in panel.folds_mm:
        pdf.line(*page_xy(a), *page_xy(b))
    pdf.set_dash_pattern()
    for a, b in (*panel.pleat_places_mm, *panel.pleat_arrows_mm):
        pdf.line(*page_xy(a), *page_xy(b))
    pdf.set_draw_color(108, 52, 131)
    for button in panel.buttons:
        x, y = page_xy(button.centre_mm)
        r = button.radius_mm
        pdf.ellipse(x - r, y - r, 2 * r, 2 * r)
        pdf.polyline([page_xy(p) for p in button.hole_mm])
    pdf.set_draw_color(17, 122, 101)
    for pocket in panel.pockets:
        pdf.polyline([page_xy(p) for p in pocket.line_mm])
    pdf.set_draw_color(0)
    for label in panel.labels:
        _draw_label(pdf, label, page_xy)


PATTERN_PDF_DATE = datetime(2000, 1, 1, tzinfo=timezone.utc)


def sheet_pdf(sheet: Sheet) -> FPDF:
    pdf = FPDF(orientation="P", unit="mm", format="A4")
    pdf.set_auto_page_break(False)
    pdf.set_title(_latin1(f"{sheet.kind} sewing pattern"))
    pdf.set_creator("GarmentDreamer")
    # a fixed date: the same pattern prints to the same bytes (its /ID hashes the date), whichever run wrote it
    pdf.set_creation_date(PATTERN_PDF_DATE)
    rows, cols = tile_grid(sheet)
    tiles = printed_tiles(sheet)
    _cover(pdf, sheet, rows, cols, {tile: page for page, tile in enumerate(tiles, start=2)})
    for r, c in tiles:
        _tile(pdf, sheet, r, c, rows, cols)
    return pdf


def write_pattern_pdf(sheet: Sheet, path: str | Path) -> Path:
    path = Path(path)
    sheet_pdf(sheet).output(str(path))
    return path
