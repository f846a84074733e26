"""pattern.json is read back by pygarment's own loader (``pattern.core.BasicPattern``, pygarment 2.0.2): panels,
edges, stitches, opening labels and edge lengths survive, curves keep their control points, and the rigid frames
place every panel where its 3D points are under pygarment's rotation convention (``pattern.rotation``)."""

from __future__ import annotations

import json

import numpy as np
import pytest
import svgpathtools as svgpath
from scipy.spatial.transform import Rotation

from hand_patterns import bodice_panel, skirt, tank
from pipeline.errors import InvalidInput
from pipeline.pattern.export import garmentcode_spec, layout_sheet, rigid_frame, write_pattern_json
from pipeline.pattern.model import EdgeRef, PanelEdge, Pattern, PatternStitch

# pygarment's wheel installs its packages at top level (pattern, garmentcode, meshgen); only the loader and its
# rotation helpers are needed, and they import numpy and svgpathtools alone (see the Makefile).
try:
    from pattern import core as pygarment_core
    from pattern import rotation as pygarment_rotation
    from pattern import utils as pygarment_utils
except ImportError as exc:  # a missing loader must fail the suite, not skip the one test that checks the layout
    raise ImportError("pygarment is missing: `make install` installs it (pip install --no-deps pygarment==2.0.2)"
                      ) from exc

# pygarment's rotation helpers build np.matrix objects.
pytestmark = pytest.mark.filterwarnings("ignore:the matrix subclass:PendingDeprecationWarning")


class Loader(pygarment_core.ParametrizedPattern):
    """pygarment's loader (ParametrizedPattern: BasicPattern with its parameters and constraints) plus the y flip its drawing subclass (wrappers.VisPattern) gives ``_edge_as_curve``: curves come
    out in image coordinates, vertices flipped alongside."""

    def _flip_y(self, point):
        flipped = list(point)
        flipped[1] *= -1
        return flipped

    def curve(self, panel: str, edge: int):
        """The loader's own curve for an edge, mirrored back to pattern coordinates (cm)."""
        vertices = np.array(self.pattern["panels"][panel]["vertices"], dtype=float) * [1, -1]
        seg = self._edge_as_curve(vertices, self.pattern["panels"][panel]["edges"][edge])
        return seg.scaled(1, -1)


def load(path) -> Loader:
    return Loader(str(path))


def test_pygarment_reads_back_panels_edges_stitches_and_lengths(tmp_path):
    for pattern in (skirt(), tank()):
        path = write_pattern_json(pattern, tmp_path / f"{pattern.kind}_specification.json")
        loaded = load(path)
        assert loaded.properties["units_in_meter"] == 100
        assert not loaded.is_self_intersecting()
        assert loaded.panel_order() == [p.name for p in pattern.panels]
        assert sorted(loaded.pattern["panels"]) == sorted(p.name for p in pattern.panels)
        assert len(loaded.pattern["stitches"]) == len(pattern.stitches)
        for stitch, read in zip(pattern.stitches, loaded.pattern["stitches"]):
            assert (read[0]["panel"], read[0]["edge"]) == (stitch.a.panel, stitch.a.edge)
            assert (read[1]["panel"], read[1]["edge"]) == (stitch.b.panel, stitch.b.edge)
            assert (len(read) == 3 and read[2] == "right_wrong") == (not stitch.reverse)
        for panel in pattern.panels:
            edges = loaded.pattern["panels"][panel.name]["edges"]
            assert len(edges) == len(panel.edges)
            for i, edge in enumerate(panel.edges):
                length_cm = loaded.curve(panel.name, i).length(error=1e-10)
                # Truth: the edge's own Bezier, measured by svgpathtools from our metres (not by our polyline).
                pts = [complex(*p) * 100 for p in (panel.corners_m[edge.start], *edge.control_m,
                                                      panel.corners_m[edge.end])]
                truth = {2: svgpath.Line, 3: svgpath.QuadraticBezier, 4: svgpath.CubicBezier}[len(pts)](*pts)
                assert abs(length_cm - truth.length(error=1e-10)) < 0.01, (panel.name, i)  # 0.1 mm
                assert edges[i].get("label", "") == edge.label


def test_curves_keep_their_control_points_and_types(tmp_path):
    loaded = load(write_pattern_json(tank(), tmp_path / "tank.json"))
    edges = loaded.pattern["panels"]["bodice"]["edges"]
    assert edges[1]["curvature"]["type"] == "cubic" and edges[2]["curvature"]["type"] == "quadratic"
    assert "curvature" not in edges[0]
    side, neck = loaded.curve("bodice", 1), loaded.curve("bodice", 2)
    assert isinstance(side, svgpath.CubicBezier) and isinstance(neck, svgpath.QuadraticBezier)
    assert abs(side.control1 - complex(46, 15)) < 1e-9 and abs(side.control2 - complex(46, 35)) < 1e-9
    assert abs(neck.control - complex(20, 40)) < 1e-9
    # The relative encoding is pygarment's: rel_to_abs_2d turns it back into our absolute control point.
    panel = loaded.pattern["panels"]["bodice"]
    s, e = panel["vertices"][2], panel["vertices"][3]
    np.testing.assert_allclose(pygarment_utils.rel_to_abs_2d(s, e, edges[2]["curvature"]["params"][0]), [20, 40])


def test_extras_sit_beside_the_layout_and_name_openings_and_folds(tmp_path):
    spec = json.loads(write_pattern_json(skirt(), tmp_path / "skirt.json").read_text())
    extras = spec["garmentdreamer"]
    assert extras["kind"] == "skirt" and extras["design"] == {"pleats": 1}
    assert sorted((o["panel"], o["edge"], o["label"]) for o in extras["openings"]) == [
        ("back", 0, "hem"), ("back", 2, "waist"), ("front", 0, "hem"), ("front", 2, "waist")]
    # a knife pleat is creased at its right edge and laid onto its left (pipeline.pattern.export.marks)
    assert extras["folds"] == {"front": [{"u_from_cm": 10.0, "u_to_cm": 15.0, "kind": "knife", "fold_u_cm": [15.0],
                                          "placement_u_cm": [10.0]}]}
    assert load(tmp_path / "skirt.json").spec["garmentdreamer"] == extras  # the loader carries it along


def test_flat_frames_put_panels_side_by_side(tmp_path):
    loaded = load(write_pattern_json(skirt(), tmp_path / "skirt.json"))
    boxes = []
    for name in ("front", "back"):
        panel = loaded.pattern["panels"][name]
        assert panel["rotation"] == [0, 0, 0]
        world = np.array([np.asarray(loaded._point_in_3D(v, panel["rotation"], panel["translation"])).ravel()
                          for v in panel["vertices"]])
        assert np.allclose(world[:, 2], 0)
        boxes.append((world[:, 0].min(), world[:, 0].max()))
    assert boxes[0][1] < boxes[1][0], boxes  # no overlap along X


def test_rigid_frame_places_panels_in_pygarments_convention(tmp_path):
    rng = np.random.default_rng(7)
    pattern = tank()
    placements, truth = {}, {}
    for k, panel in enumerate(pattern.panels):
        rotation = Rotation.from_euler("xyz", [25 + 40 * k, -35, 60], degrees=True)
        shift_m = rng.uniform(-0.5, 0.5, 3)
        uv = np.concatenate([panel.corners_m, panel.edge_points(1, 9)])
        xyz = rotation.apply(np.c_[uv, np.zeros(len(uv))]) + shift_m
        placements[panel.name] = (uv, xyz)
        truth[panel.name] = rotation.apply(np.c_[panel.corners_m, np.zeros(4)]) + shift_m

    loaded = load(write_pattern_json(pattern, tmp_path / "placed.json", placements))
    for name, corners_m in truth.items():
        panel = loaded.pattern["panels"][name]
        matrix = np.asarray(pygarment_rotation.euler_xyz_to_R(panel["rotation"]))
        world_cm = np.array(panel["vertices"]) @ matrix[:, :2].T + np.array(panel["translation"])
        np.testing.assert_allclose(world_cm, corners_m * 100, atol=1e-6)
        by_loader = np.array([np.asarray(loaded._point_in_3D(v, panel["rotation"], panel["translation"])).ravel()
                              for v in panel["vertices"]])
        np.testing.assert_allclose(by_loader, corners_m * 100, atol=1e-6)
        assert loaded.spec["garmentdreamer"]["frame_rms_cm"][name] < 1e-6


def test_a_bent_panel_gets_its_best_rigid_frame_and_the_bend_is_reported(tmp_path):
    """A panel wrapped a quarter turn around a 20 cm cylinder: the frame is the chord plane's, the rms its bend."""
    pattern = skirt()
    uv = np.stack(np.meshgrid(np.linspace(0, 0.6, 31), np.linspace(0, 0.5, 11)), -1).reshape(-1, 2)
    radius_m = 0.6 / (np.pi / 2)
    angle = uv[:, 0] / radius_m
    xyz = np.c_[radius_m * np.sin(angle), uv[:, 1], radius_m * (np.cos(angle) - 1)]
    spec = json.loads(write_pattern_json(pattern, tmp_path / "bent.json", {"front": (uv, xyz)}).read_text())
    rms = spec["garmentdreamer"]["frame_rms_cm"]["front"]
    # Truth, worked out here: the residual of the same points against their best plane (PCA, not Kabsch) is a
    # lower bound; a rigid frame that also keeps lengths along the arc cannot do better than that.
    centred = xyz - xyz.mean(axis=0)
    plane_rms_cm = np.sqrt(np.mean((centred @ np.linalg.svd(centred)[2][2]) ** 2)) * 100
    assert plane_rms_cm <= rms < plane_rms_cm + 0.5, (plane_rms_cm, rms)  # 3.57 and 3.78 cm when written
    rotation = Rotation.from_euler("xyz", spec["pattern"]["panels"]["front"]["rotation"], degrees=True)
    normal = rotation.apply([0, 0, 1])
    chord_normal = np.array([np.sin(np.pi / 4), 0, np.cos(np.pi / 4)])  # the quarter turn's mid-direction
    assert normal @ chord_normal > np.cos(np.deg2rad(2))  # and it faces the same way
    assert "back" not in spec["garmentdreamer"]["frame_rms_cm"]


def test_rigid_frame_fits_noisy_points_by_least_squares():
    rng = np.random.default_rng(3)
    uv = rng.uniform(0, 0.5, (200, 2))
    rotation = Rotation.from_euler("xyz", [10, 80, -120], degrees=True)
    xyz = rotation.apply(np.c_[uv, np.zeros(200)]) + [0.1, 1.2, -0.3]
    translation_cm, euler_deg = rigid_frame(uv, xyz + rng.normal(0, 0.001, xyz.shape))  # 1 mm noise
    fitted = Rotation.from_euler("xyz", euler_deg, degrees=True)
    assert (fitted * rotation.inv()).magnitude() < np.deg2rad(0.5)
    np.testing.assert_allclose(translation_cm, [10, 120, -30], atol=0.3)


def test_bad_inputs_name_the_field():
    uv = np.array([[0, 0], [1, 0], [2, 0]], dtype=float)
    with pytest.raises(InvalidInput, match="uv_m: expected at least 3 points not all on one line"):
        rigid_frame(uv, np.zeros((3, 3)))
    with pytest.raises(InvalidInput, match=r"xyz_m: expected an \[3, 3\] array"):
        rigid_frame(uv, np.zeros((4, 3)))
    with pytest.raises(InvalidInput, match="placements: no panel named 'sleeve'") as err:
        garmentcode_spec(skirt(), {"sleeve": (uv, np.zeros((3, 3)))})
    assert err.value.field == "placements"
    broken = tank()
    broken = type(broken)("tank", (bodice_panel(), bodice_panel()), ())
    with pytest.raises(InvalidInput, match="panel names must be unique"):
        garmentcode_spec(broken)
    panel = bodice_panel()
    open_outline = type(panel)("bodice", panel.corners_m, panel.edges[:3] + (PanelEdge(3, 1),), panel.placement)
    with pytest.raises(InvalidInput, match="edge 3 \\(3 -> 1\\) does not chain into edge 0"):
        garmentcode_spec(Pattern("tank", (open_outline,), ()))
    with pytest.raises(InvalidInput, match="a stitch names edge 7 of panel 'bodice'"):
        layout_sheet(Pattern("tank", (panel,), (PatternStitch(EdgeRef("bodice", 7), EdgeRef("bodice", 0)),)))
    with pytest.raises(InvalidInput, match="expected at least one panel"):
        layout_sheet(Pattern("empty", (), ()))


def test_a_pocket_sewn_onto_a_panels_inside_reads_back_with_its_line_in_extras(tmp_path):
    """GarmentCode's stitches join outline edges: a pocket's stitches onto its host's interior line stay out of
    them (pygarment still reads the file) and are listed under extras.sewn_on with the line in centimetres."""
    from pipeline.pattern.library.common import panel
    from pipeline.pattern.library.pockets import patch_pocket
    from pipeline.pattern.model import Placement

    host = panel("leg", [(0, 0), (0.4, 0), (0.4, 0.6), (0, 0.6)], ["hem", "side", "top", "centre"],
                 Placement("torso", {"arc": (0.0, 1.0)}))
    host, pocket, stitches = patch_pocket(host, "back", 0.2, 0.5, 0.14, 0.15, point_m=0.02)
    pattern = Pattern("pocketed", (host, pocket), stitches)
    path = write_pattern_json(pattern, tmp_path / "pocketed_specification.json")
    loaded = load(path)
    assert sorted(loaded.pattern["panels"]) == ["leg", "pocket_back"] and loaded.pattern["stitches"] == []
    extras = json.loads(path.read_text())["garmentdreamer"]
    sewn_on = extras["sewn_on"]
    assert [(s["panel"], s["edge"], s["onto"]) for s in sewn_on] == [("pocket_back", k, "leg") for k in range(4)]
    # the lines run along the pocket's own sewn edges, in the host's centimetres
    for s in sewn_on:
        start_cm = np.asarray(loaded.pattern["panels"]["pocket_back"]["vertices"][s["edge"]])
        np.testing.assert_allclose(s["line_cm"][0], start_cm, atol=1e-9)
    # the pocket's sewn edges are not openings; its top is
    assert [o["edge"] for o in extras["openings"] if o["panel"] == "pocket_back"] == [4]
    assert [o["label"] for o in extras["openings"] if o["panel"] == "pocket_back"] == ["pocket_back"]


def test_a_pouch_pocket_and_its_back_read_back_with_both_seams_and_their_sides(tmp_path):
    """A pouch is sewn along two separate chains (its bottom and top) and its back along the same two lines' loose
    side: extras.sewn_on lists all four with the side they are sewn to, pocket_sites the site's open line (between
    the chains), the two hand openings are openings turned like hems, and the sheet draws one placement line per
    seam."""
    from pipeline.pattern.export.svg import sheet_svg
    from pipeline.pattern.library.common import panel
    from pipeline.pattern.library.pockets import pouch_pocket
    from pipeline.pattern.model import Placement

    host = panel("front", [(-0.3, 0), (0.3, 0), (0.3, 0.6), (-0.3, 0.6)], ["hem", "side_p", "neck", "side_m"],
                 Placement("torso", {"arc": (np.pi, 0.0)}))
    host, parts, stitches = pouch_pocket(host, "pouch", 0.0, 0.04, 0.18, 0.36, 0.25)
    pattern = Pattern("pouched", (host, *parts), stitches)
    path = write_pattern_json(pattern, tmp_path / "pouched_specification.json")
    loaded = load(path)
    assert sorted(loaded.pattern["panels"]) == ["front", "pocket_pouch", "pocket_pouch_back"]
    extras = json.loads(path.read_text())["garmentdreamer"]
    assert [(s["panel"], s["edge"], s["line"], s["side"]) for s in extras["sewn_on"]] == [
        ("pocket_pouch", 0, "pocket_pouch:0", "outside"), ("pocket_pouch", 2, "pocket_pouch:2", "outside"),
        ("pocket_pouch_back", 0, "pocket_pouch:0", "under"), ("pocket_pouch_back", 2, "pocket_pouch:2", "under")]
    for s in extras["sewn_on"]:  # bottom left to right, top right to left, in the front's centimetres
        np.testing.assert_allclose(s["line_cm"], {0: [[-18, 4], [18, 4]], 2: [[12.5, 22], [-12.5, 22]]}[s["edge"]],
                                   atol=1e-9)
    site = extras["pocket_sites"]["front"][0]
    assert site["name"] == "pocket_pouch" and site["open_lines"] == [1]
    openings = {(o["panel"], o["edge"]): o["label"] for o in extras["openings"] if o["panel"] != "front"}
    assert openings == {(p, e): label for p in ("pocket_pouch", "pocket_pouch_back")
                        for e, label in ((1, "pocket_pouch_l"), (3, "pocket_pouch_r"))}
    assert extras["seam_allowance_mm"]["pocket_pouch"] == [10.0, 25.0, 10.0, 25.0]
    root = sheet_svg(layout_sheet(pattern))
    lines = [el for el in root.iter() if el.tag.endswith("polyline") and el.get("class") == "pocket"]
    assert len(lines) == 2 and all(len(el.get("points").split()) == 2 for el in lines)


@pytest.fixture(scope="module")
def reference_body():
    from pipeline.body import load_body

    return load_body()


def _cut(kind: str, body):
    from pipeline.parse.parser import parse_prompt
    from pipeline.pattern.cut import cut_pattern
    from pipeline.pattern.design import KIND_EXAMPLES, design_from_spec

    spec = parse_prompt(KIND_EXAMPLES[kind])
    return cut_pattern(design_from_spec(spec, 0), spec, body, 0)


def test_pygarment_reads_back_the_pattern_of_every_garment_kind(tmp_path, reference_body):
    """Every kind the library sews, cut for the reference body (no sewing) and written as the template stage writes
    it, loads in pygarment: the same panels in the same order, every stitch (those GarmentCode's layout holds, and
    the pockets sewn onto a panel's inside, kept in extras), each panel's corners in centimetres and its edges
    between them, and no panel whose outline crosses itself."""
    from pipeline.pattern.design import KINDS

    for kind in KINDS:
        pattern = _cut(kind, reference_body)
        assert pattern.kind == kind
        _reads_back(pattern, tmp_path / f"{kind.replace(' ', '_')}_specification.json", kind)


def test_pygarment_reads_back_a_halter(tmp_path, reference_body):
    """A halter top's and a halter dress's patterns (the straps sewn to each other at the centre back, no shoulder
    seams) load in pygarment as the kinds' do."""
    from pipeline.parse.parser import parse_prompt
    from pipeline.pattern.cut import cut_pattern
    from pipeline.pattern.design import design_from_spec

    for i, prompt in enumerate(("a red halter top", "a black halter dress")):
        spec = parse_prompt(prompt)
        pattern = cut_pattern(design_from_spec(spec, 0), spec, reference_body, 0)
        assert {"strap_l", "strap_r"} <= {p.name for p in pattern.panels}, prompt
        _reads_back(pattern, tmp_path / f"halter_{i}_specification.json", prompt)


def test_pygarment_reads_back_an_off_shoulder_neckline(tmp_path, reference_body):
    """An off-shoulder blouse's and dress's patterns (raglan seams, no shoulder seam, the casing a closed band
    round the neckline with the panels' edges gathered onto it) load in pygarment as the kinds' do; the casing's
    placement (its stretch stiffness) and its stitches' gathers come back in the GarmentDreamer extension."""
    from pipeline.parse.parser import parse_prompt
    from pipeline.pattern.cut import cut_pattern
    from pipeline.pattern.design import design_from_spec

    for i, prompt in enumerate(("a white off-shoulder blouse", "a black off-the-shoulder dress")):
        spec = parse_prompt(prompt)
        pattern = cut_pattern(design_from_spec(spec, 0), spec, reference_body, 0)
        assert pattern.design["neckline"] == "off_shoulder" and "casing" in {p.name for p in pattern.panels}
        path = tmp_path / f"off_shoulder_{i}_specification.json"
        _reads_back(pattern, path, prompt)
        extension = json.loads(path.read_text(encoding="utf-8"))["garmentdreamer"]
        assert extension["placements"]["casing"]["params"]["stretch_scale"] > 10.0, prompt
        gathers = [g for s, g in zip(pattern.stitches, extension["stitch_gather"]) if s.a.panel == "casing"
                   and s.b.panel != "casing"]
        assert len(gathers) == 6 and all(1.05 < g < 1.3 for g in gathers), (prompt, gathers)


def test_pygarment_reads_back_a_belt(tmp_path, reference_body):
    """A belted trench coat's and a belted dress's patterns load in pygarment: the belt's pieces are panels, the
    quarters' join at the centre front is one of GarmentCode's stitches, and each carrier (a belt end sewn onto a
    line inside the front or the back) is listed under extras.sewn_on with its line, as long as the belt is wide."""
    from pipeline.parse.parser import parse_prompt
    from pipeline.pattern.cut import cut_pattern
    from pipeline.pattern.design import design_from_spec

    for i, (prompt, pieces) in enumerate((("a beige trench coat with a belt", {"belt_back", "belt_front_l",
                                                                               "belt_front_r"}),
                                          ("a red belted dress", {"belt_back", "belt_front"}))):
        spec = parse_prompt(prompt)
        pattern = cut_pattern(design_from_spec(spec, 0), spec, reference_body, 0)
        assert pieces <= {p.name for p in pattern.panels}, prompt
        path = tmp_path / f"belt_{i}_specification.json"
        _reads_back(pattern, path, prompt)
        loaded = load(path)
        assert loaded.spec["garmentdreamer"]["design"]["belt"] is True, prompt
        joins = [s for s in loaded.pattern["stitches"] if {s[0]["panel"], s[1]["panel"]} == {"belt_front_l",
                                                                                              "belt_front_r"}]
        assert len(joins) == (len(pieces) == 3), prompt
        carriers = [s for s in loaded.spec["garmentdreamer"]["sewn_on"] if s["panel"] in pieces]
        assert len(carriers) == 4, prompt
        width_cm = 100 * float(np.ptp(pattern.panel("belt_back").corners_m[:, 1]))
        for s in carriers:
            line = np.asarray(s["line_cm"])
            assert line[0, 0] == line[1, 0] and abs(abs(line[1, 1] - line[0, 1]) - width_cm) < 1e-6, s


def _reads_back(pattern, path, kind: str) -> None:
    """``pattern`` written as the template stage writes it loads in pygarment with its panels, stitches, corners
    and edges, no panel's outline crossing itself."""
    path = write_pattern_json(pattern, path)
    loaded = load(path)
    assert loaded.properties["units_in_meter"] == 100, kind
    names = [p.name for p in pattern.panels]
    assert loaded.panel_order() == names, kind
    assert sorted(loaded.pattern["panels"]) == sorted(names), kind
    onto_lines = [s for s in pattern.stitches if s.b.line]
    assert len(loaded.pattern["stitches"]) == len(pattern.stitches) - len(onto_lines), kind
    assert len(loaded.spec["garmentdreamer"]["sewn_on"]) == len(onto_lines), kind
    for stitch, read in zip((s for s in pattern.stitches if not s.b.line), loaded.pattern["stitches"]):
        assert [(side["panel"], side["edge"]) for side in read[:2]] == [
            (stitch.a.panel, stitch.a.edge), (stitch.b.panel, stitch.b.edge)], kind
    for panel in pattern.panels:
        read = loaded.pattern["panels"][panel.name]
        np.testing.assert_allclose(read["vertices"], np.asarray(panel.corners_m) * 100, atol=1e-9,
                                   err_msg=f"{kind}: {panel.name}")
        assert [tuple(e["endpoints"]) for e in read["edges"]] == [(e.start, e.end) for e in panel.edges], kind
        assert not _crossing_edges(loaded, panel.name), (kind, panel.name, _crossing_edges(loaded, panel.name))


def _crossing_edges(loaded: Loader, panel: str) -> list[tuple[int, int]]:
    """Pairs of a panel's edges that cross, other than at a shared corner, as pygarment's curves draw them.

    pygarment's own ``is_self_intersecting`` is not used: in 2.0.2 it mirrors each curve about its chord (the
    control points go through the drawing class's y flip, the corners do not), and so finds the two halves of a
    front neckline crossing on six kinds whose necklines, drawn the right way round, do not."""
    curves = [loaded.curve(panel, i) for i in range(len(loaded.pattern["panels"][panel]["edges"]))]
    crossing = []
    for i in range(len(curves)):
        for j in range(i + 1, len(curves)):
            hits = [(t1, t2) for t1, t2 in curves[i].intersect(curves[j])
                    if not (min(t1, t2) < 1e-6 and max(t1, t2) > 1 - 1e-6)]  # one's end is the other's start
            if hits:
                crossing.append((i, j))
    return crossing
