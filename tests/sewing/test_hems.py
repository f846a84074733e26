"""A flared skirt's hem as a pattern maker draws it (cut level, no simulation): raised at the sides so each side seam
is as long as the centre line from the hip row down, squared off the side seam, the hem's length and the centre's
length kept; straight where the side seam does not flare. And the placement lays the curved hem's middle rows as
the side corners' row, not stretched round the whole arc. The sewn figures are bench.hem_level's."""

import numpy as np
import pytest

from pipeline.parse.parser import parse_prompt
from pipeline.pattern.cut import cut_pattern
from pipeline.pattern.design import design_from_spec
from pipeline.pattern.library.skirt import CurvedHem, StraightHem, level_hem
from pipeline.pattern.mesh import mesh_pattern
from pipeline.pattern.place import place_panels

FLARED = ("a blue dress", "a flared a-line skirt", "a blue shirt dress", "a navy pleated dress",
          "a black midi a-line skirt")


def _pattern(prompt: str, body, seed: int = 0):
    spec = parse_prompt(prompt)
    return cut_pattern(design_from_spec(spec, seed), spec, body, seed)


def _edge(p, label: str) -> int:
    (index,) = [i for i, e in enumerate(p.edges) if e.label == label]
    return index


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


@pytest.mark.parametrize("prompt", FLARED)
def test_a_flared_panel_s_side_seam_is_as_long_as_its_centre_line_and_the_hem_keeps_its_length(prompt, body):
    pattern = _pattern(prompt, body)
    panels = [p for p in pattern.panels if p.name in ("skirt_front", "skirt_back")]
    assert len(panels) == 2
    for p in panels:
        hem = p.edges[_edge(p, "hem")]
        assert len(hem.control_m) == 2, f"{p.name}: the hem is curved"
        side = _edge(p, "side_low_l")
        hip_corner = p.corners_m[p.edges[side].end]
        hem_line = p.edge_polyline(_edge(p, "hem"), 257)
        centre_v = float(np.interp(0.0, hem_line[:, 0], hem_line[:, 1]))
        drop_m = hip_corner[1] - centre_v
        assert abs(p.edge_length_m(side) - drop_m) < 1e-3, p.name  # the straight cut's side was 18-33 mm longer
        # the hem's lowest point is the centre, at the cut's length; the sides rise
        assert abs(hem_line[:, 1].min() - centre_v) < 1e-4 and p.corners_m[hem.start][1] > centre_v
        # squared off the side seam: the hem leaves the side corner at a right angle to it
        corner = p.corners_m[hem.end]
        along_side = _unit(hip_corner - corner)
        into_hem = _unit(np.asarray(hem.control_m[1]) - corner)
        assert abs(float(along_side @ into_hem)) < 0.02, p.name
    front, back = panels
    # front and back hems together are the design's hem girth (the curve is no shorter than the straight cut)
    flat = front.edge_length_m(_edge(front, "hem")) + back.edge_length_m(_edge(back, "hem"))
    intake = 2 * sum(f.u_to_m - f.u_from_m for f in front.folds)  # the pleats' fabric, folded under
    girth = pattern.design.get("hem_girth_m")
    if girth is not None:
        assert abs(flat - intake - girth) < 0.004


def test_the_wrap_fronts_share_the_plain_front_s_level_hem(body):
    pattern = _pattern("a navy wrap skirt", body)
    overlap, underlap, back = (pattern.panel(n) for n in ("skirt_overlap", "skirt_underlap", "skirt_back"))
    for p in (overlap, underlap, back):
        assert len(p.edges[0].control_m) == 2, p.name
    # each front's side corner is the back's (their side seams are sewn), and lies above the centre's hem
    assert np.allclose(overlap.corners_m[1], back.corners_m[1], atol=1e-9)
    assert np.allclose(underlap.corners_m[0], back.corners_m[0], atol=1e-9)
    # the overlap's inner corner and the underlap's are on the same curve, mirrored: the hem's two layers coincide
    lines = [p.edge_polyline(0, 129) for p in (overlap, underlap)]
    for line in lines:
        other = lines[1] if line is lines[0] else lines[0]
        u = line[:, 0][(line[:, 0] > other[:, 0].min()) & (line[:, 0] < other[:, 0].max())]
        assert len(u) > 10
        assert np.abs(np.interp(u, line[:, 0], line[:, 1]) - np.interp(u, other[:, 0], other[:, 1])).max() < 1e-4


def test_unflared_and_short_steep_panels_keep_a_straight_hem():
    assert isinstance(level_hem(0.25, 0.80, 0.24, 0.40), StraightHem)  # a pencil skirt tapering to the hem
    assert isinstance(level_hem(0.25, 0.80, 0.2505, 0.40), StraightHem)
    # 5 cm from the hip row to the hem, flaring 25 cm a side: a cone from the waist, not a hem to raise
    assert isinstance(level_hem(0.25, 0.80, 0.50, 0.75), StraightHem)
    curved = level_hem(0.25, 0.80, 0.40, 0.45)
    assert isinstance(curved, CurvedHem)
    assert curved.point(0.0) == pytest.approx((0.0, 0.45))
    assert curved.point(-1.0) == pytest.approx((-curved.corner_r[0], curved.corner_r[1]))


def test_sub_curves_of_the_hem_follow_the_hem():
    hem = level_hem(0.25, 0.80, 0.40, 0.45)
    c0, c1 = hem.controls(-0.3, 1.0)
    p0, p1 = np.array(hem.point(-0.3)), np.array(hem.point(1.0))
    t = np.linspace(0.0, 1.0, 9)[:, None]
    piece = (1 - t) ** 3 * p0 + 3 * (1 - t) ** 2 * t * np.array(c0) + 3 * (1 - t) * t**2 * np.array(c1) + t**3 * p1
    whole = np.array([hem.point(f) for f in np.linspace(-0.3, 1.0, 9)])
    assert np.abs(piece - whole).max() < 1e-9


def test_the_curved_hem_s_middle_is_laid_as_its_corners_row(body):
    pattern = _pattern("a blue dress", body)
    meshes, _ = mesh_pattern(pattern, 1500)
    placed = place_panels(pattern, meshes, body)
    for k, p in enumerate(pattern.panels):
        if p.name not in ("skirt_front", "skirt_back"):
            continue
        hem = meshes[k].edge_vertices[_edge(p, "hem")]
        flat = np.linalg.norm(np.diff(meshes[k].uv_m[hem], axis=0), axis=1)
        laid = np.linalg.norm(np.diff(placed[k][hem], axis=0), axis=1)
        # laid on its own rows the middle's few centimetres were spread round the half-girth (up to 6x)
        assert laid.max() / flat.max() < 1.6, p.name
