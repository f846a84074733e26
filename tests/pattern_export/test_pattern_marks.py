"""What a pattern maker needs beyond the outlines, read back from the files by other libraries (ezdxf,
ElementTree, pypdf, pygarment's loader): buttons and buttonholes, pocket placement lines, matching notches, the seam
allowance's cut line, and pleat fold / placement lines with their arrows. Truths are the hand patterns' numbers
(hand_patterns.py), the Bezier outlines measured by svgpathtools, and the design's own counts."""

from __future__ import annotations

import json
import re
import xml.etree.ElementTree as ET

import ezdxf
import numpy as np
import pytest
import svgpathtools as svgpath
from pypdf import PdfReader

from hand_patterns import (BODICE_H_M, BODICE_W_M, BUTTON_V_M, PLACKET_W_M, POCKET_CHAIN_M, SKIRT_H_M, SKIRT_W_M,
                           bodice_segments_mm, box_pleated, buttoned_front, skirt, tank)
from pipeline.pattern.design import KIND_EXAMPLES
from pipeline.pattern.export import write_pattern_files

NS = {"svg": "http://www.w3.org/2000/svg"}
LAYERS = ("CUT", "SEAM", "GRAIN", "NOTCH", "FOLD", "BUTTON", "POCKET", "LABEL")


@pytest.fixture(scope="module")
def body():
    from pipeline.body import load_body

    return load_body()


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    out = {}
    for pattern in (skirt(), tank(), buttoned_front(), box_pleated()):
        folder = tmp_path_factory.mktemp(pattern.kind.replace(" ", "_"))
        write_pattern_files(pattern, folder)
        out[pattern.kind] = folder
    return out


def dxf_block(folder, panel: str):
    doc = ezdxf.readfile(folder / "pattern.dxf")
    auditor = doc.audit()
    assert not auditor.has_errors, [str(e) for e in auditor.errors]
    return doc, doc.blocks.get(f"PANEL_{panel}")


def svg_layer(folder, panel: str, layer: str) -> ET.Element:
    root = ET.parse(folder / "pattern.svg").getroot()
    group = root.find(f"svg:g[@class='panel'][@data-name='{panel}']", NS)
    return group.find(f"svg:g[@data-layer='{layer}']", NS)


def svg_points(element: ET.Element, height_mm: float) -> np.ndarray:
    """An SVG polyline / polygon's points in sheet mm (y up)."""
    pts = np.array([[float(v) for v in p.split(",")] for p in element.get("points").split()])
    return np.c_[pts[:, 0], height_mm - pts[:, 1]]


def texts(block) -> dict[str, list[np.ndarray]]:
    out: dict[str, list[np.ndarray]] = {}
    for t in block.query("TEXT"):
        out.setdefault(t.dxf.text, []).append(np.array([t.dxf.align_point.x, t.dxf.align_point.y]))
    return out


def test_every_panel_carries_the_eight_named_layers_in_svg_and_dxf(files):
    root = ET.parse(files["buttoned front"] / "pattern.svg").getroot()
    for index, group in enumerate(root.findall("svg:g[@class='panel']", NS)):
        layers = [g.get("data-layer") for g in group.findall("svg:g[@class='layer']", NS)]
        assert layers == list(LAYERS)
        assert [g.get("id") for g in group.findall("svg:g[@class='layer']", NS)] == [
            f"panel-{index}-{name}" for name in LAYERS]
    doc = ezdxf.readfile(files["buttoned front"] / "pattern.dxf")
    assert set(LAYERS) <= {layer.dxf.name for layer in doc.layers}
    assert doc.layers.get("CUT").dxf.linetype == "DASHED" and doc.header["$INSUNITS"] == 4


def test_buttons_and_buttonholes_sit_where_the_design_puts_them(files):
    folder = files["buttoned front"]
    _, block = dxf_block(folder, "placket")
    circles = block.query("CIRCLE[layer=='BUTTON']")
    assert len(circles) == len(BUTTON_V_M) == buttoned_front().design["buttons"]
    centres = sorted((c.dxf.center.x, c.dxf.center.y) for c in circles)
    truth = sorted((PLACKET_W_M / 2 * 1000, v * 1000) for v in BUTTON_V_M)
    np.testing.assert_allclose(centres, truth, atol=1e-6)
    assert all(abs(c.dxf.radius - 6.5) < 1e-9 for c in circles)
    holes = block.query("LWPOLYLINE[layer=='BUTTON']")
    assert len(holes) == len(BUTTON_V_M)
    for hole in holes:
        pts = np.array([p[:2] for p in hole.get_points()])
        slit = pts[2:4]  # bar, slit, bar: the slit runs along the row of buttons (the placket's length, V)
        assert abs(slit[0, 0] - slit[1, 0]) < 1e-9 and abs(abs(slit[1, 1] - slit[0, 1]) - (13.0 + 3.0)) < 1e-9
        assert min(abs(slit.mean(axis=0)[1] - v * 1000) for v in BUTTON_V_M) < 1e-9
    # no button anywhere else, and the count written beside them
    _, front = dxf_block(folder, "front")
    assert not front.query("CIRCLE") and not front.query("*[layer=='BUTTON']")
    assert "5 buttons \u00d813 mm, 5 buttonholes 16 mm" in texts(block)
    svg = svg_layer(folder, "placket", "BUTTON")
    assert len(svg.findall("svg:circle[@class='button']", NS)) == 5
    assert len(svg.findall("svg:polyline[@class='buttonhole']", NS)) == 5


def _segments_cross(a0, a1, b0, b1) -> np.ndarray:
    """[n, m] whether segment i of a (a0[i] -> a1[i]) properly crosses segment j of b."""
    def side(p, q, r):
        return np.sign((q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1]) - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0]))
    A0, A1, B0, B1 = a0[:, None], a1[:, None], b0[None], b1[None]
    return (side(A0, A1, B0) * side(A0, A1, B1) < 0) & (side(B0, B1, A0) * side(B0, B1, A1) < 0)


def _point_segment_mm(points: np.ndarray, loop: np.ndarray) -> np.ndarray:
    """Distance of each point to the closed polyline ``loop``."""
    a, b = loop, np.roll(loop, -1, axis=0)
    ab = b - a
    t = np.clip(np.einsum("pkd,kd->pk", points[:, None] - a[None], ab) / np.maximum((ab * ab).sum(1), 1e-12), 0, 1)
    nearest = a[None] + t[..., None] * ab[None]
    return np.linalg.norm(points[:, None] - nearest, axis=2).min(axis=1)


def _winding(points: np.ndarray, loop: np.ndarray) -> np.ndarray:
    d = loop[None] - points[:, None]
    angle = np.arctan2(d[..., 1], d[..., 0])
    turn = np.diff(np.concatenate([angle, angle[:, :1]], axis=1), axis=1)
    return np.round(((turn + np.pi) % (2 * np.pi) - np.pi).sum(axis=1) / (2 * np.pi))


@pytest.mark.parametrize("kind", sorted(KIND_EXAMPLES))
def test_every_kinds_sheet_cuts_outside_its_stitch_lines_and_marks_its_design(kind, body):
    """Each library kind (seed 0), cut for the reference body: every panel's cut line is one simple loop round its
    outline, at least the seam allowance from it everywhere; the sheet draws as many buttons, pocket placement
    lines and pleat fold lines as the design has buttons, pockets and pleats."""
    from pipeline.parse.parser import parse_prompt
    from pipeline.pattern.cut import cut_pattern
    from pipeline.pattern.design import design_from_spec
    from pipeline.pattern.export import layout_sheet
    from pipeline.pattern.export.svg import sheet_svg

    spec = parse_prompt(KIND_EXAMPLES[kind])
    design = design_from_spec(spec, 0)
    pattern = cut_pattern(design, spec, body, 0)
    sheet = layout_sheet(pattern)
    root = ET.fromstring(ET.tostring(sheet_svg(sheet)))  # as a reader sees the file: namespaced
    seam, _ = _stated_allowances_mm_of(root)
    for panel in sheet.panels:
        cut, outline = panel.cut_mm, panel.outline_mm()
        a0, a1 = cut, np.roll(cut, -1, axis=0)
        crossing = _segments_cross(a0, a1, a0, a1)
        assert not crossing.any(), (panel.name, np.argwhere(crossing)[:4])
        assert (_winding(outline, cut) == 1).all(), panel.name  # the outline lies inside the cut line
        assert _point_segment_mm(outline, cut).min() > seam - 0.1, (panel.name, _point_segment_mm(outline, cut).min())
    buttons = design.buttons if design.closure in ("buttons", "half_placket") else 0
    assert len(root.findall(".//svg:circle[@class='button']", NS)) == buttons
    assert len(root.findall(".//svg:polyline[@class='buttonhole']", NS)) == buttons
    # cargo: back, thigh and flap, x 2; a pouch: its top and bottom seams (its back is sewn along the same two)
    pockets = {"none": 0, "patch": 2, "jeans": 2, "cargo": 6, "pouch": 2}[design.pockets]
    # other layers sewn on along a line get the same placement line (a wrap skirt's underlap on the overlap)
    layers = sum(1 for p in pattern.panels for site in p.sites if not site.name.startswith("pocket"))
    assert layers == (1 if kind == "wrap skirt" else 0)
    assert len(root.findall(".//svg:polyline[@class='pocket']", NS)) == pockets + layers
    folds = 2 * design.pleats * (2 if design.pleat_kind == "box" else 1)  # front and back panel
    if design.skirt == "gathered" and design.category == "skirt":
        # a gathered skirt's fullness is taken up at the band in knife tucks, which its panels carry as folds
        folds = sum(len(p.folds) for p in pattern.panels)
        assert folds >= 2
    assert len(root.findall(".//svg:line[@class='fold']", NS)) == folds
    if buttons:
        assert any(f"{buttons} buttons" in (t.text or "") for t in root.iter(f"{{{NS['svg']}}}text"))


def test_the_pocket_placement_line_is_the_stitch_chain_on_its_host(files):
    folder = files["buttoned front"]
    _, block = dxf_block(folder, "front")
    lines = block.query("LWPOLYLINE[layer=='POCKET']")
    assert len(lines) == 1 and not lines[0].closed
    np.testing.assert_allclose([p[:2] for p in lines[0].get_points()], np.array(POCKET_CHAIN_M) * 1000, atol=1e-6)
    assert "pocket_chest" in texts(block)
    root = ET.parse(folder / "pattern.svg").getroot()
    height = float(root.get("height")[:-2])
    pocket = svg_layer(folder, "front", "POCKET").find("svg:polyline[@class='pocket']", NS)
    assert pocket.get("data-name") == "pocket_chest"
    drawn = svg_points(pocket, height)
    # the same chain, moved with the panel: its shape is the chain's to a thousandth of a mm
    np.testing.assert_allclose(drawn - drawn[0], (np.array(POCKET_CHAIN_M) - POCKET_CHAIN_M[0]) * 1000, atol=1e-3)
    # and the pocket panel itself is no host: no placement line of its own
    assert not dxf_block(folder, "pocket_chest")[1].query("*[layer=='POCKET']")


def test_notches_are_labelled_so_the_two_panels_of_a_seam_match(files):
    """Skirt: S1 sews the front's right side (up from (600, 0)) to the back's left side (down from (0, 500)),
    reversed: the front's start meets the back's end, both at the hem. So S1.1 sits 10 mm above the hem on both
    panels and S1.2 10 mm under the waist; S2 (front's left side down, back's right side up) the other way round.
    Tank: S2 is not reversed (starts meet), so its .1 is at the bodice's top and at the back's bottom."""
    _, front = dxf_block(files["skirt"], "front")
    _, back = dxf_block(files["skirt"], "back")
    for block in (front, back):
        assert len(block.query("LINE[layer=='NOTCH']")) == 4
        for name, v_mm in (("S1.1", 10.0), ("S1.2", 490.0), ("S2.1", 490.0), ("S2.2", 10.0)):
            assert abs(_labelled_notch(block, name)[1] - v_mm) < 1e-6, name
    _, bodice = dxf_block(files["tank"], "bodice")
    _, tank_back = dxf_block(files["tank"], "back")
    assert abs(_labelled_notch(bodice, "S2.1")[1] - (BODICE_H_M * 1000 - 10)) < 1e-6
    assert abs(_labelled_notch(tank_back, "S2.1")[1] - 10.0) < 1e-6


def _labelled_notch(block, name: str) -> np.ndarray:
    """Where on the outline the notch that the label ``name`` stands beside is cut (its label is 8 mm from its tip
    along the edge; the next notch is further)."""
    (at,) = texts(block)[name]
    lines = block.query("LINE[layer=='NOTCH']")
    tips = np.array([[e.dxf.end.x, e.dxf.end.y] for e in lines])
    distance = np.linalg.norm(tips - at, axis=1)
    nearest = int(np.argmin(distance))
    assert distance[nearest] == pytest.approx(8.0) and np.sort(distance)[1] > 8.5, (name, distance)
    return np.array([lines[nearest].dxf.start.x, lines[nearest].dxf.start.y])


def _stated_allowances_mm(folder) -> tuple[float, float]:
    """The seam and hem allowances as the legend states them."""
    return _stated_allowances_mm_of(ET.parse(folder / "pattern.svg").getroot())


def _stated_allowances_mm_of(root: ET.Element) -> tuple[float, float]:
    legend = " ".join(t.text for t in root.findall("svg:g[@id='legend']/svg:text", NS))
    seam = float(re.search(r"(\d+(?:\.\d+)?) mm on seams", legend).group(1))
    hem = float(re.search(r"(\d+(?:\.\d+)?) mm at hems", legend).group(1))
    return seam, hem


def test_the_cut_line_of_a_rectangle_is_its_allowances_outside_it(files):
    seam, hem = _stated_allowances_mm(files["skirt"])
    assert (seam, hem) == (10.0, 25.0)
    _, front = dxf_block(files["skirt"], "front")
    cut = front.query("LWPOLYLINE[layer=='CUT']")
    assert len(cut) == 1 and cut[0].closed
    w, h = SKIRT_W_M * 1000, SKIRT_H_M * 1000
    # hem (bottom) 25 mm down, the sides and the waist 10 mm out: mitred corners
    truth = sorted([(-seam, -hem), (w + seam, -hem), (w + seam, h + seam), (-seam, h + seam)])
    np.testing.assert_allclose(sorted(p[:2] for p in cut[0].get_points()), truth, atol=0.1)
    seam_line = front.query("LWPOLYLINE[layer=='SEAM']")
    np.testing.assert_allclose(sorted(p[:2] for p in seam_line[0].get_points()), sorted([(0, 0), (w, 0), (w, h), (0, h)]))
    extras = json.loads((files["skirt"] / "pattern.json").read_text())["garmentdreamer"]
    assert extras["seam_allowance_mm"]["front"] == [hem, seam, seam, seam]


def test_the_cut_line_of_curved_edges_keeps_the_stated_distance(files):
    """The bodice: a 25 mm hem, a cubic side seam and a quadratic neckline at 10 mm. Every point of the cut line
    lies its edge's allowance from the true Bezier outline (svgpathtools, 20k samples an edge) within 0.1 mm,
    except round the corners, where the mitre carries a seam's allowance out to the hem's line."""
    seam, hem = _stated_allowances_mm(files["tank"])
    allowance = [hem, seam, seam, seam]
    _, bodice = dxf_block(files["tank"], "bodice")
    cut = np.array([p[:2] for p in bodice.query("LWPOLYLINE[layer=='CUT']")[0].get_points()])
    t = np.linspace(0, 1, 20001)
    curves = [np.array([[seg.point(x).real, seg.point(x).imag] for x in t]) for seg in bodice_segments_mm()]
    from scipy.spatial import cKDTree

    trees = [cKDTree(c) for c in curves]
    along_edges = 0
    for point in cut:
        dist, index = zip(*(tree.query(point) for tree in trees))
        nearest = int(np.argmin(dist))
        assert min(dist) > seam - 0.1, (point, dist)  # never nearer the outline than the least allowance
        if 0 < index[nearest] < len(t) - 1:  # the nearest outline point is inside an edge, not its corner
            assert abs(dist[nearest] - allowance[nearest]) < 0.1, (point, nearest, dist[nearest])
            along_edges += 1
    assert along_edges > 0.9 * len(cut), (along_edges, len(cut))
    assert np.ptp(cut[:, 0]) > BODICE_W_M * 1000 + 45 + 2 * seam - 0.1  # the side's 45 mm bulge and both seams


def test_pleats_show_their_fold_line_placement_line_and_arrow(files):
    """Knife pleat over 100-150 mm: creased at 150, laid onto 100, the arrow from 150 to 100. Box pleat over
    300-400 mm: creased at 300 and 400, both laid onto 350."""
    for kind, folds_x, places_x, arrows in (("skirt", [150.0], [100.0], [(150.0, 100.0)]),
                                             ("box pleated", [300.0, 400.0], [350.0], [(300.0, 350.0), (400.0, 350.0)])):
        doc, front = dxf_block(files[kind], "front")
        lines = front.query("LINE[layer=='FOLD']")
        dashed = [e for e in lines if e.dxf.linetype.upper() != "CONTINUOUS"]
        solid = [e for e in lines if e.dxf.linetype.upper() == "CONTINUOUS"]
        assert sorted(e.dxf.start.x for e in dashed) == pytest.approx(folds_x)
        for e in dashed:  # fold lines run the panel's height
            assert e.dxf.start.x == pytest.approx(e.dxf.end.x) and abs(e.dxf.end.y - e.dxf.start.y) == pytest.approx(SKIRT_H_M * 1000)
        vertical = [e for e in solid if abs(e.dxf.start.x - e.dxf.end.x) < 1e-9 and abs(e.dxf.end.y - e.dxf.start.y) > 400]
        assert sorted(e.dxf.start.x for e in vertical) == pytest.approx(places_x)
        shafts = [e for e in solid if abs(e.dxf.start.y - e.dxf.end.y) < 1e-9]
        np.testing.assert_allclose(sorted((e.dxf.start.x, e.dxf.end.x) for e in shafts), sorted(arrows), atol=1e-9)
        heads = [e for e in solid if e not in vertical and e not in shafts]
        assert len(heads) == 2 * len(arrows)
        for tail, tip in arrows:  # each head starts at its arrow's tip and goes back towards the tail
            mine = [e for e in heads if abs(e.dxf.start.x - tip) < 1e-9 and np.sign(e.dxf.end.x - tip) == np.sign(tail - tip)]
            assert len(mine) == 2, (tail, tip)
        svg = svg_layer(files[kind], "front", "FOLD")
        assert len(svg.findall("svg:line[@class='fold']", NS)) == len(folds_x)
        assert len(svg.findall("svg:line[@class='place']", NS)) == len(places_x)
        assert len(svg.findall("svg:line[@class='pleat-arrow']", NS)) == 3 * len(arrows)
        assert not dxf_block(files[kind], "back")[1].query("LINE[layer=='FOLD']")
    extras = json.loads((files["box pleated"] / "pattern.json").read_text())["garmentdreamer"]
    fold = extras["folds"]["front"][0]
    assert fold["fold_u_cm"] == pytest.approx([30.0, 40.0]) and fold["placement_u_cm"] == pytest.approx([35.0])


def test_pygarments_loader_reads_the_file_and_carries_the_new_extras(files):
    from pattern import core as pygarment_core

    path = files["buttoned front"] / "pattern.json"
    loaded = pygarment_core.ParametrizedPattern(str(path))
    assert sorted(loaded.pattern["panels"]) == ["front", "placket", "pocket_chest"]
    extras = loaded.spec["garmentdreamer"]
    assert extras == json.loads(path.read_text())["garmentdreamer"]
    buttons = extras["buttons"]["placket"]
    assert [b["v_cm"] for b in buttons] == pytest.approx([v * 100 for v in BUTTON_V_M])
    assert all(b["diameter_mm"] == pytest.approx(13.0) and b["buttonhole_mm"] == pytest.approx(16.0) for b in buttons)
    site = extras["pocket_sites"]["front"][0]
    assert site["name"] == "pocket_chest" and site["line_cm"] == pytest.approx(np.array(POCKET_CHAIN_M) * 100)
    # the pocket's mouth is turned like a hem; its three sewn sides and the front's seams get the seam allowance
    assert extras["seam_allowance_mm"]["pocket_chest"] == [10.0, 10.0, 10.0, 25.0]
    assert extras["seam_allowance_mm"]["front"] == [25.0, 10.0, 10.0, 10.0]


def test_the_pdf_prints_the_cut_line_and_states_the_allowances(files):
    from pypdf.generic import ContentStream

    from pipeline.pattern.export import layout_sheet
    from pipeline.pattern.export.pdf import TILE_MM, printed_tiles

    PT_PER_MM = 72 / 25.4
    reader = PdfReader(files["skirt"] / "pattern.pdf")
    cover = " ".join(reader.pages[0].extract_text().split())
    assert "10 mm on seams" in cover and "25 mm at hems" in cover
    sheet = layout_sheet(skirt())
    drawn = []
    for (r, c), page in zip(printed_tiles(sheet), reader.pages[1:], strict=True):
        for operands, op in ContentStream(page.get_contents(), reader).operations:
            if op in (b"m", b"l"):
                drawn.append((float(operands[0]) / PT_PER_MM - 10 + c * TILE_MM[0],
                              sheet.height_mm - r * TILE_MM[1] - (297 - float(operands[1]) / PT_PER_MM - 10)))
    drawn = np.array(drawn)
    front = next(p for p in sheet.panels if p.name == "front")
    w, h = SKIRT_W_M * 1000, SKIRT_H_M * 1000
    for corner in np.array([(-10, -25), (w + 10, -25), (w + 10, h + 10), (-10, h + 10)]) + front.offset_mm:
        assert np.min(np.linalg.norm(drawn - corner, axis=1)) < 0.01, corner
