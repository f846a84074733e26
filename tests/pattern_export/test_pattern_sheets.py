"""pattern.svg / .dxf / .pdf read back by other libraries (ElementTree + svgpathtools, ezdxf, pypdf): true scale,
a known panel's outline length and area against its geometry worked out by hand, layers and blocks, A4 tiles with
a 10 cm test square."""

from __future__ import annotations

import os
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import ezdxf
import numpy as np
import pytest
import svgpathtools as svgpath
from pypdf import PdfReader
from pypdf.generic import ContentStream

from hand_patterns import BODICE_H_M, BODICE_W_M, SKIRT_H_M, SKIRT_W_M, bodice_area_mm2, bodice_perimeter_mm, skirt, tank
from pipeline.pattern.export import PATTERN_FILES, layout_sheet, write_pattern_files
from pipeline.pattern.export.pdf import TILE_MM, printed_tiles
from pipeline.pattern.model import Pattern

NS = {"svg": "http://www.w3.org/2000/svg"}
PT_PER_MM = 72 / 25.4


def many_panels() -> Pattern:
    """Eight copies of the tank's panels under new names: a layout wider and taller than one A4 page."""
    base = tank()
    panels = []
    for k in range(4):
        for p in base.panels:
            panels.append(type(p)(f"{p.name}{k}", p.corners_m, p.edges, p.placement, p.folds))
    return Pattern("eight", tuple(panels), ())


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    out = {}
    for pattern in (tank(), skirt(), many_panels()):
        folder = tmp_path_factory.mktemp(pattern.kind)
        assert write_pattern_files(pattern, folder) == list(PATTERN_FILES)
        out[pattern.kind] = folder
    return out


def svg_panels(root) -> dict[str, ET.Element]:
    return {g.get("data-name"): g for g in root.findall("svg:g[@class='panel']", NS)}


def test_all_four_files_are_written(files):
    for folder in files.values():
        for name in PATTERN_FILES:
            assert (folder / name).stat().st_size > 500, name


def test_the_same_pattern_writes_the_same_bytes_a_second_later(files, tmp_path):
    """No time stamps nor fresh GUIDs in the files: a job's pattern files match the same garment's from
    ``generate`` or from another run (DXF and PDF writers stamp both by default)."""
    time.sleep(1.1)
    write_pattern_files(tank(), tmp_path)
    for name in PATTERN_FILES:
        assert (tmp_path / name).read_bytes() == (files["tank"] / name).read_bytes(), name


HASH_SEEDS_THAT_SWAPPED_THE_DXF_CLASSES = ("0", "4")
"""Two PYTHONHASHSEEDs under which ezdxf's own writer put a new document's LAYOUT and ACDBPLACEHOLDER classes in
opposite orders (ezdxf 1.4, checked by hand: the bare ``ezdxf.new`` document's bytes differ between them)."""


def test_the_same_pattern_writes_the_same_bytes_in_processes_that_hash_strings_differently(files, tmp_path):
    """A worker and ``generate`` are separate processes with their own string hashing: the pattern's files must
    not depend on it (a CI run once saw pattern.dxf's classes swapped between the two)."""
    script = ("import sys; sys.path[:0] = sys.argv[2:]; from hand_patterns import tank; "
              "from pipeline.pattern.export import write_pattern_files; write_pattern_files(tank(), sys.argv[1])")
    tests_dir, repo = Path(__file__).resolve().parent, Path(__file__).resolve().parents[2]
    for seed in HASH_SEEDS_THAT_SWAPPED_THE_DXF_CLASSES:
        out = tmp_path / seed
        out.mkdir()
        subprocess.run([sys.executable, "-c", script, str(out), str(tests_dir), str(repo)], check=True,
                       env={**os.environ, "PYTHONHASHSEED": seed}, timeout=120)
        for name in PATTERN_FILES:
            assert (out / name).read_bytes() == (files["tank"] / name).read_bytes(), (seed, name)


def test_svg_is_true_scale_and_the_bodice_outline_has_its_length(files):
    root = ET.parse(files["tank"] / "pattern.svg").getroot()
    width, height = root.get("width"), root.get("height")
    assert width.endswith("mm") and height.endswith("mm")
    view = [float(v) for v in root.get("viewBox").split()]
    assert view[:2] == [0, 0] and view[2] == float(width[:-2]) and view[3] == float(height[:-2])  # 1 unit = 1 mm
    bodice = svg_panels(root)["bodice"]
    path = svgpath.parse_path(bodice.find("svg:g[@data-layer='SEAM']/svg:path[@class='seam']", NS).get("d"))
    assert abs(path.length(error=1e-9) - bodice_perimeter_mm()) < 0.1
    xmin, xmax, ymin, ymax = path.bbox()
    assert abs((xmax - xmin) - (BODICE_W_M + 0.75 * 0.06) * 1000) < 1e-6  # a cubic whose controls sit 6 cm out bulges 4.5
    assert abs((ymax - ymin) - BODICE_H_M * 1000) < 1e-6
    names = [t.text for t in bodice.findall("svg:g[@data-layer='LABEL']/svg:text[@class='name']", NS)]
    assert names == ["bodice"]


def test_svg_panels_do_not_overlap_and_carry_grain_notches_folds(files):
    root = ET.parse(files["skirt"] / "pattern.svg").getroot()
    panels = svg_panels(root)
    assert sorted(panels) == ["back", "front"]
    # the cut lines (the seam allowance outside the outlines) do not overlap
    boxes = {}
    for n, g in panels.items():
        pts = np.array([[float(v) for v in p.split(",")] for p in
                        g.find("svg:g[@data-layer='CUT']/svg:polygon", NS).get("points").split()])
        boxes[n] = (pts[:, 0].min(), pts[:, 0].max(), pts[:, 1].min(), pts[:, 1].max())
    (a, b) = boxes.values()
    assert a[1] < b[0] or b[1] < a[0] or a[3] < b[2] or b[3] < a[2], boxes
    for name, group in panels.items():
        shaft = group.find("svg:g[@data-layer='GRAIN']/svg:line", NS)
        x1, y1, x2, y2 = (float(shaft.get(k)) for k in ("x1", "y1", "x2", "y2"))
        assert x1 == x2 and y2 < y1  # along V, pointing up the sheet (SVG y grows down)
        assert y1 - y2 > 0.5 * SKIRT_H_M * 1000
        # Two stitched side seams: a notch near each end of each.
        assert len(group.findall("svg:g[@data-layer='NOTCH']/svg:line[@class='notch']", NS)) == 4
        text = group.find("svg:g[@data-layer='LABEL']", NS)
        assert sorted(t.text for t in text.findall("svg:text[@class='stitch']", NS)) == ["S1", "S2"]
        assert sorted(t.text for t in text.findall("svg:text[@class='notch']", NS)) == ["S1.1", "S1.2", "S2.1", "S2.2"]
        assert sorted(t.text for t in text.findall("svg:text[@class='opening']", NS)) == ["hem", "waist"]
    fold_layer = {n: g.find("svg:g[@data-layer='FOLD']", NS) for n, g in panels.items()}
    folds = fold_layer["front"].findall("svg:line[@class='fold']", NS) + fold_layer["front"].findall(
        "svg:line[@class='place']", NS)
    assert len(folds) == 2 and not list(fold_layer["back"])
    fold_x = sorted(float(f.get("x1")) for f in folds)
    assert abs((fold_x[1] - fold_x[0]) - 50.0) < 1e-6  # the 10-15 cm pleat, 50 mm wide
    assert all(abs(abs(float(f.get("y2")) - float(f.get("y1"))) - SKIRT_H_M * 1000) < 1e-6 for f in folds)


def test_dxf_blocks_layers_units_and_the_bodice_cut_line(files):
    doc = ezdxf.readfile(files["tank"] / "pattern.dxf")
    auditor = doc.audit()
    assert not auditor.has_errors and not auditor.has_fixes, [str(e) for e in auditor.errors + auditor.fixes]
    assert doc.header["$INSUNITS"] == 4
    assert {"CUT", "SEAM", "GRAIN", "NOTCH", "LABEL", "FOLD", "BUTTON", "POCKET"} <= {layer.dxf.name for layer in doc.layers}
    inserts = {e.dxf.name: e for e in doc.modelspace().query("INSERT")}
    assert sorted(inserts) == ["PANEL_back", "PANEL_bodice"]
    block = doc.blocks.get("PANEL_bodice")
    assert len(block.query("LWPOLYLINE[layer=='CUT']")) == 1 and block.query("LWPOLYLINE[layer=='CUT']")[0].closed
    cuts = block.query("LWPOLYLINE[layer=='SEAM']")  # the stitch line: the outline itself
    assert len(cuts) == 1 and cuts[0].closed
    points = np.array([p[:2] for p in cuts[0].get_points()])
    closed = np.vstack([points, points[:1]])
    perimeter = np.linalg.norm(np.diff(closed, axis=0), axis=1).sum()
    area = 0.5 * np.sum(points[:, 0] * np.roll(points[:, 1], -1) - np.roll(points[:, 0], -1) * points[:, 1])
    assert abs(perimeter - bodice_perimeter_mm()) < 0.1
    assert abs(area - bodice_area_mm2()) < 0.001 * bodice_area_mm2()
    assert len(block.query("LINE[layer=='NOTCH']")) == 4
    assert len(block.query("LINE[layer=='GRAIN']")) == 5  # shaft and two arrowheads
    assert [t.dxf.text for t in block.query("TEXT[layer=='LABEL']") if t.dxf.text == "bodice"] == ["bodice"]
    back = doc.blocks.get("PANEL_back").query("LWPOLYLINE[layer=='SEAM']")[0]
    back_pts = np.array([p[:2] for p in back.get_points()])
    np.testing.assert_allclose(np.ptp(back_pts, axis=0), [BODICE_W_M * 1000, BODICE_H_M * 1000])
    # The inserts lay the two blocks side by side without overlap.
    x_ranges = []
    for name, insert in inserts.items():
        pts = np.array([p[:2] for p in doc.blocks.get(name).query("LWPOLYLINE[layer=='CUT']")[0].get_points()])
        x_ranges.append(tuple(pts[:, 0].min() + insert.dxf.insert.x + [0, np.ptp(pts[:, 0])]))
    x_ranges.sort()
    assert x_ranges[0][1] < x_ranges[1][0]




# Counted by hand from the layout rules (20 mm margins, 30 mm gaps, a 40 mm band for the scale bar and legend,
# 190 x 277 mm tiles): the skirt's panels are 620 x 535 mm with their allowances (10 mm, 25 mm under the hem), so the
# sheet is 20 + 620 + 30 + 620 + 20 = 1310 wide and 20 + 535 + 40 + 20 = 615 high -> 7 columns x 3 rows; the cut
# lines' bottom (y = 60) reaches 1 mm into the bottom row (y < 615 - 2 x 277 = 61): all 21 tiles print.
PRINTED_TILES = {"skirt": 21}


def test_pdf_pages_are_a4_with_a_10_cm_test_square_and_tiles(files):
    for kind, folder in files.items():
        reader = PdfReader(folder / "pattern.pdf")
        sheet = layout_sheet({"tank": tank, "skirt": skirt, "eight": many_panels}[kind]())
        assert len(reader.pages) == 1 + PRINTED_TILES.get(kind, len(printed_tiles(sheet))), kind
        for page in reader.pages:
            assert abs(float(page.mediabox.width) / PT_PER_MM - 210) < 0.1
            assert abs(float(page.mediabox.height) / PT_PER_MM - 297) < 0.1
        first = ContentStream(reader.pages[0].get_contents(), reader)
        squares = [ops for ops, op in first.operations if op == b"re"
                   and abs(abs(float(ops[2])) - 100 * PT_PER_MM) < 0.01 and abs(abs(float(ops[3])) - 100 * PT_PER_MM) < 0.01]
        assert len(squares) == 1, kind
        text = " ".join(page.extract_text() for page in reader.pages[1:])
        for panel in sheet.panels:
            assert panel.name in text, (kind, panel.name)
    assert len(PdfReader(files["eight"] / "pattern.pdf").pages) > 4  # really tiled


def test_pdf_tile_draws_the_skirt_panel_at_true_scale(files):
    """The skirt's layout fits one column; its front panel's outline on the tiles spans 600 x 500 mm once the tile
    offsets are undone."""
    reader = PdfReader(files["skirt"] / "pattern.pdf")
    sheet = layout_sheet(skirt())
    xs, ys = [], []
    for (r, c), page in zip(printed_tiles(sheet), reader.pages[1:], strict=True):
        ops = ContentStream(page.get_contents(), reader).operations
        for operands, op in ops:
            if op in (b"m", b"l"):
                # page pt (y up from the page bottom) -> sheet mm
                x_mm = float(operands[0]) / PT_PER_MM - 10 + c * TILE_MM[0]
                y_mm = sheet.height_mm - r * TILE_MM[1] - (297 - float(operands[1]) / PT_PER_MM - 10)
                xs.append(x_mm)
                ys.append(y_mm)
    front = next(p for p in sheet.panels if p.name == "front")
    corners = np.array([[0, 0], [SKIRT_W_M, 0], [SKIRT_W_M, SKIRT_H_M], [0, SKIRT_H_M]]) * 1000 + front.offset_mm
    drawn = np.c_[xs, ys]
    for corner in corners:  # every corner of the panel is a drawn vertex, to 0.01 mm
        assert np.min(np.linalg.norm(drawn - corner, axis=1)) < 0.01, corner


def test_panel_names_that_are_not_dxf_or_latin1_safe(tmp_path):
    base = tank()
    odd = [type(p)(name, p.corners_m, p.edges, p.placement) for p, name in zip(base.panels, ("left/front", "dos ½ ✂"))]
    pattern = Pattern("odd", tuple(odd), ())
    write_pattern_files(pattern, tmp_path)
    doc = ezdxf.readfile(tmp_path / "pattern.dxf")
    assert sorted(e.dxf.name for e in doc.modelspace().query("INSERT")) == ["PANEL_dos____", "PANEL_left_front"]
    root = ET.parse(tmp_path / "pattern.svg").getroot()
    assert sorted(svg_panels(root)) == sorted(["left/front", "dos ½ ✂"])
    assert "left/front" in PdfReader(tmp_path / "pattern.pdf").pages[1].extract_text()
