"""Bottoms and assemblies sewn on the cloth engine at the draft budget, each kind once for the whole module:
pockets (their own panels sewn onto the legs' inside), circle / gathered / tiered skirts, jumpsuits and overalls.
Each passes issue 16's checks, and the word that made it changes the mesh (a pocket is a boundary loop and a
second layer; a circle skirt's hem is wide; tiers are ridges)."""

import numpy as np
import pytest

from pipeline.cloth.contact_check import cloth_crosses
from pipeline.parse.parser import parse_prompt
from pipeline.pattern.design import KIND_EXAMPLES
from pipeline.presets import get_preset
from pipeline.template.checks import template_metrics
from pipeline.template.sewn import sew_template

from .panels import distance_to_panel_m

pytestmark = pytest.mark.slow

CATEGORY_OPENINGS = {"skirt": {"waist", "hem"}, "trousers": {"waist", "leg_l", "leg_r"},
                     "shorts": {"waist", "leg_l", "leg_r"}, "jumpsuit": {"neck", "arm_l", "arm_r", "leg_l", "leg_r"}}
KINDS = ("jeans", "cargo trousers", "circle skirt", "gathered skirt", "tiered skirt", "wrap skirt", "jumpsuit",
         "overalls")


class _SewnOnce(dict):
    """Each kind's example prompt sewn once for the module, when a test first asks (seed 0, the draft preset's
    budget): a ``-k`` run sews only the kinds it needs."""

    def __init__(self, body) -> None:
        super().__init__()
        self.body = body

    def __missing__(self, kind: str):
        spec = parse_prompt(KIND_EXAMPLES[kind])
        self[kind] = (spec, sew_template(spec, 0, get_preset("draft").template, self.body))
        return self[kind]


@pytest.fixture(scope="module")
def sewn(body):
    return _SewnOnce(body)


@pytest.mark.parametrize("kind", KINDS)
def test_the_sewn_kind_passes_the_template_checks(kind, sewn, body):
    from pipeline.pattern.sewing import pattern_stitches

    spec, t = sewn[kind]
    assert t.pattern.kind == kind
    labels = [o.label for o in t.openings]
    m = template_metrics(body, t.vertices, t.faces, labels, spec.category)
    assert m["manifold_with_boundary"], "one connected piece whose boundary is its openings"
    # the category's openings, and beyond them only pockets' mouths
    category_openings = CATEGORY_OPENINGS[spec.category]
    assert category_openings <= set(labels)
    assert all(label.startswith("pocket_") for label in set(labels) - category_openings), labels
    assert len(labels) == len(set(labels))
    assert m["min_angle_deg"] >= 20.0 and m["degenerate_faces"] == 0
    assert m["self_intersections"] == 0
    assert not cloth_crosses(t.vertices, t.faces, body.vertices, body.faces)
    assert m["vertex_count"] <= get_preset("draft").template.vertex_budget
    g, offsets = t.sewn.garment, np.cumsum([0] + [len(x.uv_m) for x in t.sewn.meshes])
    for s in pattern_stitches(t.pattern, t.sewn.meshes):
        a = g.vertex_map[offsets[s.panel_a] + s.a]
        b = g.vertex_map[offsets[s.panel_b] + s.b]
        assert np.max(np.linalg.norm(g.vertices_m[a] - g.vertices_m[b], axis=1)) <= 1e-3


def _panel_vertices(t, prefix: str) -> np.ndarray:
    names = [p.name for p in t.pattern.panels]
    ids = [i for i, n in enumerate(names) if n.startswith(prefix)]
    return np.isin(t.sewn.garment.panel_id, ids)


def test_pockets_are_sewn_on_layers_with_their_own_mouths(sewn, body):
    _, jeans = sewn["jeans"]
    _, cargo = sewn["cargo trousers"]
    assert sorted(o.label for o in jeans.openings) == ["leg_l", "leg_r", "pocket_back_l", "pocket_back_r",
                                                       "pocket_front_l", "pocket_front_r", "waist"]
    assert {"pocket_cargo_l", "pocket_cargo_r", "pocket_cargo_l_flap", "pocket_cargo_r_flap"} <= {
        o.label for o in cargo.openings}
    query = body.distance_query()
    for t in (jeans, cargo):
        pocket = _panel_vertices(t, "pocket_back_")
        assert pocket.sum() >= 20, "a pocket is a meshed panel, not paint"
        # the host's fabric under the pocket: vertices of the back panels inside the pockets' footprint
        v = t.vertices
        d = query.signed_distance(v)
        for side in "lr":
            mouth = next(o for o in t.openings if o.label == f"pocket_back_{side}")
            centre = v[mouth.loop].mean(axis=0)
            own = pocket & (np.linalg.norm(v - centre, axis=1) < 0.12) & _panel_vertices(t, f"pocket_back_{side}")
            under = _panel_vertices(t, f"back_{side}") & (np.linalg.norm(v - centre, axis=1) < 0.12)
            # the pocket stands off the leg by about a layer of cloth over the host fabric under it
            gap = np.median(d[own]) - np.median(d[under])
            assert 0.001 < gap < 0.03, f"pocket {side}: {gap * 1000:.1f} mm over its host"


def _panel_exact(t, name: str) -> np.ndarray:
    """Vertices of the one panel ``name`` (``_panel_vertices`` takes a prefix: a pocket's name is its flap's)."""
    return t.sewn.garment.panel_id == t.pattern.panel_index(name)


def _angle_round_leg_deg(body, side: str, point: np.ndarray) -> float:
    """Angle of ``point`` round the body's own thigh at its height (about the centroid of the leg's slab of body
    vertices): 0 at the front (+Z), 90 at the leg's outside."""
    sign = 1.0 if side == "l" else -1.0
    v = body.vertices
    slab = v[(np.abs(v[:, 1] - point[1]) < 0.01) & (sign * v[:, 0] > 0.02) & (sign * v[:, 0] < 0.25)]  # not the hand
    radial = point - slab.mean(axis=0)
    return float(np.degrees(np.arctan2(sign * radial[0], radial[2])))


def test_a_cargo_pocket_sits_round_the_thigh_a_hand_below_the_crotch_under_its_flap(sewn, body):
    _, cargo = sewn["cargo trousers"]
    v = cargo.vertices
    crotch_y = body.measurements.heights_m["crotch"]
    for side in "lr":
        pocket = _panel_exact(cargo, f"pocket_cargo_{side}")
        top_y = v[pocket, 1].max()
        assert 0.06 <= crotch_y - top_y <= 0.14, f"{side}: mouth {(crotch_y - top_y) * 100:.1f} cm below the crotch"
        # round the thigh towards its outside (90 deg), not on its front (0 deg: main's pockets, 2-9 deg; these
        # measure ~40 deg, the 16 cm pocket then reaching from the front to the side line)
        angle = _angle_round_leg_deg(body, side, v[pocket].mean(axis=0))
        assert 30.0 <= angle <= 100.0, f"{side}: the pocket's centre is {angle:.0f} deg round the leg from the front"
        # the flap hangs over the mouth and lies on the pocket (main's, at the crotch, stood off it: median 14 mm,
        # up to 35 mm; these: ~9 mm, up to 17 mm, the flap's free edge still a layer or two off the pocket)
        flap = _panel_exact(cargo, f"pocket_cargo_{side}_flap")
        assert v[flap, 1].min() < top_y - 0.01, "the flap covers the mouth"
        over = v[flap & (v[:, 1] < top_y - 0.005)]
        gap = distance_to_panel_m(cargo, over, f"pocket_cargo_{side}")
        assert len(over) >= 3 and np.median(gap) < 0.012 and gap.max() < 0.02, (
            f"{side}: the flap stands {np.median(gap) * 1000:.1f} (up to {gap.max() * 1000:.1f}) mm off the pocket")


def test_jeans_have_a_back_yoke_of_their_own_deeper_at_the_centre_back(sewn):
    _, jeans = sewn["jeans"]
    for side in "lr":
        seams = {(s.a.panel, s.b.panel) for s in jeans.pattern.stitches if f"yoke_{side}" in (s.a.panel, s.b.panel)}
        # sewn to the band, to its back below it, to the front pocket's facing at the outseam and to the other yoke
        assert {p for pair in seams for p in pair} == {f"yoke_{side}", "band_back", f"back_{side}",
                                                       f"pocket_front_{side}", "yoke_" + ("r" if side == "l" else "l")}
    v = jeans.vertices
    yoke = _panel_exact(jeans, "yoke_l") | _panel_exact(jeans, "yoke_r")
    assert yoke.sum() >= 20, "the yoke is meshed cloth"
    assert v[yoke, 1].min() > v[_panel_vertices(jeans, "pocket_back_"), 1].max(), "the back pockets sit below it"
    x = np.abs(v[yoke, 0])
    centre_low, side_low = v[yoke][x < 0.03, 1].min(), v[yoke][x > 0.8 * x.max(), 1].min()
    assert centre_low < side_low - 0.015, f"the yoke seam: {centre_low:.3f} m at the centre, {side_low:.3f} at the side"


def test_jeans_front_pockets_are_curved_mouths_at_the_hip_over_a_facing(sewn, body):
    _, jeans = sewn["jeans"]
    v, h = jeans.vertices, body.measurements.heights_m
    for side in "lr":
        mouth = next(o for o in jeans.openings if o.label == f"pocket_front_{side}")
        front, facing = _panel_exact(jeans, f"front_{side}"), _panel_exact(jeans, f"pocket_front_{side}")
        assert facing.sum() >= 8, "the pocket's inside is a panel of its own"
        ring = v[mouth.loop]
        # on the front, at the hip, on the body's own side
        assert np.all(ring[:, 2] > 0) and np.all(np.sign(ring[:, 0]) == (1 if side == "l" else -1))
        assert h["hip"] - 0.05 < ring[:, 1].mean() < h["waist"] + 0.02
        # the front's edge of the mouth is a curve: it runs down and out, and its middle bows off the chord
        edge = v[mouth.loop[front[mouth.loop]]]
        assert np.ptp(edge[:, 1]) > 0.04 and np.ptp(edge[:, 0]) > 0.04
        ends = edge[[np.argmax(edge[:, 1]), np.argmin(edge[:, 1])]]
        chord = (ends[1] - ends[0]) / np.linalg.norm(ends[1] - ends[0])
        off = np.linalg.norm(np.cross(edge - ends[0], chord), axis=1)
        assert off.max() > 0.01, f"{side}: the mouth is a straight slit ({off.max() * 1000:.1f} mm off its chord)"


def test_a_wrap_skirts_overlap_lies_over_its_underlap_and_its_edge_is_the_opening(sewn, body):
    _, wrap = sewn["wrap skirt"]
    assert {"skirt_overlap", "skirt_underlap", "skirt_back"} <= {p.name for p in wrap.pattern.panels}
    assert sorted(o.label for o in wrap.openings) == ["hem", "waist"]
    v, h = wrap.vertices, body.measurements.heights_m
    over, under = _panel_exact(wrap, "skirt_overlap"), _panel_exact(wrap, "skirt_underlap")
    # two layers at the centre front, from the hips down: the overlap outside the underlap
    centre = (np.abs(v[:, 0]) < 0.04) & (v[:, 1] < h["hip"] + 0.03) & (v[:, 1] > h["hip"] - 0.15) & (v[:, 2] > 0)
    assert (centre & over).sum() >= 3 and (centre & under).sum() >= 3, "both fronts cross the centre front"
    assert np.median(v[centre & over, 2]) > np.median(v[centre & under, 2]) + 0.002
    # the overlap's front edge is open from the hem to just under the band: the hem loop climbs it
    hem = next(o for o in wrap.openings if o.label == "hem")
    waist = next(o for o in wrap.openings if o.label == "waist")
    climbed = v[hem.loop][over[hem.loop]]
    cut = wrap.pattern.panel("skirt_overlap").corners_m[:, 1]
    assert np.ptp(climbed[:, 1]) > 0.8 * np.ptp(cut), "the overlap's front edge is open from the hem up"
    assert climbed[:, 1].max() > v[waist.loop, 1].min() - 0.08, "... to just under the band"
    # held at the waist by its closed band: it hangs where it was cut, not slid down over the hips
    assert waist.center_m[1] > wrap.pattern.panel("band_front").corners_m[:, 1].max() - 0.06


def _girth_at(t, y: float, band: float = 0.015) -> float:
    """Convex girth of the garment's slab at height ``y``."""
    from scipy.spatial import ConvexHull

    v = t.vertices[np.abs(t.vertices[:, 1] - y) < band][:, [0, 2]]
    return float(ConvexHull(v).area) if len(v) >= 3 else 0.0


def test_a_circle_skirt_hem_is_more_than_twice_a_pencil_skirts(sewn, body):
    from pipeline.pattern.cut import cut_pattern
    from pipeline.pattern.design import design_from_spec

    _, circle = sewn["circle skirt"]
    spec = parse_prompt("a tight black pencil mini skirt")
    pencil = cut_pattern(design_from_spec(spec, 0), spec, body, 0)
    pencil_hem = sum(p.edge_length_m(i) for p, i, _ in ((pencil.panel(n), e, l) for n, e, l in pencil.opening_edges())
                     if p.edges[i].label == "hem")
    circle_hem = next(o for o in circle.openings if o.label == "hem").perimeter_m
    assert circle_hem > 2.0 * pencil_hem, (circle_hem, pencil_hem)
    assert len(circle.pattern.panels) == 10, "eight gores and a two-piece band"


def _sewn_height_range(t, prefix: str) -> tuple[float, float]:
    """Lowest and highest sewn height of the panels named ``prefix*`` (the skirt settles a few cm on the hips)."""
    y = t.vertices[_panel_vertices(t, prefix), 1]
    return float(y.min()), float(y.max())


def test_a_gathered_skirt_is_cut_wider_than_its_band_and_its_fullness_reaches_the_hem(sewn):
    _, gathered = sewn["gathered skirt"]
    design = gathered.metrics["design"]
    assert design["skirt"] == "gathered" and design["gather"] >= 1.4
    front = gathered.pattern.panel("skirt_front")
    fabric_m = 2 * (front.corners_m[:, 0].max() - front.corners_m[:, 0].min())
    band_girth_m = sum(p.edge_length_m([e.label for e in p.edges].index("waist"))
                       for p in (gathered.pattern.panel("band_front"), gathered.pattern.panel("band_back")))
    assert fabric_m > 1.35 * band_girth_m, "the skirt is cut wider than its band"
    assert len(front.folds) >= 2, "the extra fabric is tucked at the band"
    hem = next(o for o in gathered.openings if o.label == "hem").perimeter_m
    assert hem > 1.3 * band_girth_m


def test_tiers_step_out_under_each_seam(sewn):
    _, tiered = sewn["tiered skirt"]
    assert tiered.metrics["design"]["tiers"] == 2
    for t in range(2):
        _, seam = _sewn_height_range(tiered, f"tier{t}_")
        below, above = _girth_at(tiered, seam - 0.05), _girth_at(tiered, seam + 0.015)
        assert below > 1.04 * above, f"no ridge under tier {t}'s seam: {below:.3f} vs {above:.3f} m"


def test_jumpsuit_and_overalls_are_one_garment_from_neck_to_legs(sewn):
    _, jumpsuit = sewn["jumpsuit"]
    _, overalls = sewn["overalls"]
    for t in (jumpsuit, overalls):
        names = {p.name for p in t.pattern.panels}
        assert {"front", "back", "front_l", "front_r", "back_l", "back_r"} <= names
        span = t.vertices[:, 1].max() - t.vertices[:, 1].min()
        assert span > 1.1, "shoulders to ankles"
    assert overalls.metrics["design"]["straps"] == "bib"
    # front bodice corners: 4 the side neck point, 5 the centre-front neck: the bib's square front is cut deeper
    drop = lambda t: t.pattern.panel("front").corners_m[4, 1] - t.pattern.panel("front").corners_m[5, 1]  # noqa: E731
    assert drop(overalls) > drop(jumpsuit) + 0.04
    assert not any(p.name.startswith("sleeve") for p in overalls.pattern.panels)
    assert any(o.label.startswith("pocket_") for o in overalls.openings)
