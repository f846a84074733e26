"""Lapels and a fall collar: a tailored jacket's or coat's front turned back over the chest.

Above the top button the fronts are cut away in a straight line from the break point (where the front edge starts
to turn back, just above the top button) up to the side neck point. The lower stretch of that line, from the break
point to the gorge point, is the roll line: a lapel panel is sewn along it, drafted as the front's own extension (the
part of the front a tailor turns back, drawn in the front's pattern space, so it is cut on the front's grain) and
laid turned back over the chest (pipeline.pattern.turn). The upper stretch, gorge point to side neck point, and the
back neckline take a fall collar: a flat ring-sector collar (pipeline.pattern.library.collars) turned down over the
shoulders, the upper back and the upper chest. Lapel and collar meet at the gorge point, where the lapel's top edge
and the collar's end leave it at an angle: the notch. A peak lapel's point rises above the gorge point towards the
collar, whose end is then cut back further. Below the break point the front is as it was: an open front's edge, or
the placket of a buttoned or double-breasted front, which stops at the break point.

Every edge the lapels and the collar leave open is labelled ``neck``: with a placket it is the neck opening (from one
break point round the back neck to the other), on an open front it is part of the ``front`` loop.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from pipeline.pattern.library.closures import (
    DOUBLE_BREASTED_OVERLAP_M, PLACKET_MESH_SCALE, PLACKET_WIDTH_M, button_positions,
)
from pipeline.pattern.library.collars import arc_edge, collar_stitches
from pipeline.pattern.library.common import mirrored, panel, stitch
from pipeline.pattern.library.tops import BodiceCut, bodice_panel
from pipeline.pattern.model import Button, PatternPanel, PatternStitch, Placement

LAPEL_OPENING = "neck"


@dataclass(frozen=True)
class LapelStyle:
    width_m: tuple[float, float]
    """Range (the seed picks) of the lapel's width at its point, across the roll line."""
    point_rise_m: float
    """How far the lapel's point sits beyond the gorge point along the roll line: < 0 below it (a notched lapel's
    top edge falls away from the notch), > 0 above it (a peak lapel points up at the collar)."""
    collar_cutback_m: float
    """How far the collar's outer corners are drawn back from its ends (the collar's side of the notch)."""


LAPEL_STYLES: dict[str, LapelStyle] = {
    # the notch opens about 55 deg: the lapel's top edge 30 deg below square to the roll line, the collar's end
    # 25 deg back from square
    "notched": LapelStyle((0.065, 0.08), -0.04, 0.025),
    # the peak's top edge rises 20 deg; the collar's end is cut back 40 deg, so the two stay apart
    "peak": LapelStyle((0.08, 0.095), 0.03, 0.045),
}
"""Lapel styles by the word that asks for them (design.lapels); ``none`` keeps the plain neckline."""

BREAK_LEAVE_DEG = 38.0
"""The lapel's outer edge leaves the break point at this angle to the roll line: the lapel's corner there (a
narrower one is a sliver the mesher cannot keep above the 20 deg the checks ask)."""
LAPEL_MESH_SCALE = 0.7
"""The lapels are meshed at this fraction of the garment's edge length: a draft coat's 2.4 cm edges leave only three
rows across a 7 cm lapel, whose crease row (pipeline.pattern.sewing.CREASE_BEND_SCALE) would then be a third of it."""
FALL_COLLAR_BACK_TURN = 0.3
"""The fall collar's seam turns this fraction of a full circle along the back neckline when laid flat (its front
stretches, along the fronts' straight cut, are straight): its outer edge is then long enough for the collar to
lie down over the shoulders and the back. A ring sector turning all along its seam (a peter pan's) stood its front
up off the chest, where the seam it is sewn to is straight."""
BACK_ARC_PIECES = 4
"""Cubic pieces of the collar's outer edge round the back."""
SHOULDER_TURN_DEG = 45.0
"""How far the collar's seam turns at each side neck point, where the fronts' straight cut meets the back neckline
and the collar fans out over the shoulder: its outer edge there is an arc of the collar's depth round the corner.
Without it (the fronts' stretches tangent to the back's arc) the outer edge was too short to lie over the shoulder
and one end stood up there, 5 cm off the body."""
SHOULDER_FAN_PIECES = 2
FALL_COLLAR_HEIGHT_M = (0.05, 0.06)
"""Range of the collar's depth from its seam to its outer edge."""
GORGE_M = (0.07, 0.09)
"""Range of the gorge point's distance down the neckline from the side neck point (the collar's front reach)."""
TOP_BUTTON_BELOW_BREAK_M = 0.025
"""The top button sits this far below the break point (the roll line starts just above it)."""
MIN_LAPEL_RUN_M = 0.12
"""The roll line is at least this long (a break point too near the neck leaves no lapel)."""


@dataclass(frozen=True)
class LapelCut:
    style: str
    """A key of LAPEL_STYLES."""
    break_y_m: float
    """Height of the break point: the foot of the roll line, just above the top button."""
    gorge_m: float
    """Distance from the side neck point down the neckline to the gorge point (where lapel and collar meet)."""
    width_m: float
    """The lapel's width at its point, across the roll line."""
    collar_height_m: float


def lapel_cut(body, bodice: BodiceCut, style: str, high_break: bool, rng) -> LapelCut:
    """The lapels for ``body``: a jacket breaks between the waist and the chest (the seed says where), a coat or a
    double-breasted front (``high_break``) at the chest; widths and the collar's depth within the style's ranges."""
    if style not in LAPEL_STYLES:
        raise ValueError(f"lapels: unknown style {style!r} (expected one of {', '.join(LAPEL_STYLES)})")
    h = body.measurements.heights_m
    if high_break:
        break_y = h["chest"] - rng.uniform("lapel_break", 0.0, 0.06)
    else:
        break_y = h["waist"] + (h["chest"] - h["waist"]) * rng.uniform("lapel_break", 0.35, 0.6)
    top = bodice.neck_y_m - MIN_LAPEL_RUN_M - GORGE_M[1]
    break_y = float(np.clip(break_y, bodice.hem_y_m + 0.1, top))
    lo, hi = LAPEL_STYLES[style].width_m
    return LapelCut(style=style, break_y_m=break_y, gorge_m=float(rng.uniform("gorge", *GORGE_M)),
                    width_m=float(rng.uniform("lapel_width", lo, hi)),
                    collar_height_m=float(rng.uniform("collar_height", *FALL_COLLAR_HEIGHT_M)))


def front_overlap_m(closure: str) -> float:
    """How far the fronts overlap below the break point: none on an open front, the placket's width when buttoned."""
    return {"open": 0.0, "buttons": PLACKET_WIDTH_M, "double_breasted": DOUBLE_BREASTED_OVERLAP_M}[closure]


def roll_line(cut: BodiceCut, lapel: LapelCut, closure: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(break point, gorge point, side neck point) of the +U front, in its pattern space."""
    neck = np.array([cut.neck_x_m, cut.neck_y_m])
    foot = np.array([0.5 * front_overlap_m(closure), lapel.break_y_m])
    along = (foot - neck) / np.linalg.norm(foot - neck)
    return foot, neck + lapel.gorge_m * along, neck


def lapel_fronts(cut: BodiceCut, lapel: LapelCut, closure: str, buttons: int
                 ) -> tuple[PatternPanel, PatternPanel | None, PatternPanel]:
    """(front_l, placket or None, front_r): the bodice's fronts cut straight from the break point to the side neck
    point (``roll_p`` below the gorge point, ``neck_p`` above it); ``closure`` ``open`` (the fronts' edges below the
    break point are the opening ``front``), ``buttons`` or ``double_breasted`` (a placket as wide as the overlap from
    the hem to the break point, ``buttons`` on it from just below the break point down)."""
    whole = bodice_panel("front", cut, True)
    c = whole.corners_m
    foot, gorge, neck = roll_line(cut, lapel, closure)
    w = float(foot[0])
    y_hem = float(c[0][1])
    corners = [(w, y_hem), tuple(c[1]), tuple(c[2]), tuple(c[3]), tuple(neck), tuple(gorge), tuple(foot)]
    labels = ["hem", "side_p", "armhole_p", "shoulder_p", "neck_p", "roll_p", "front" if w == 0.0 else "placket_p"]
    armhole = whole.edges[[e.label for e in whole.edges].index("armhole_p")].control_m
    params = dict(whole.placement.params)
    theta0, theta1 = params["arc"]
    mid = 0.5 * (theta0 + theta1)
    # a placket takes its share of the front's arc at the centre (as pipeline.pattern.library.closures lays it)
    half_arc = abs(theta1 - theta0) * w / max(float(c[1][0] - c[0][0]), 1e-6)
    front_p = panel("front_l", corners, labels, Placement("torso", dict(params, arc=(mid - half_arc, theta1))),
                    {2: armhole})
    front_m = mirrored(front_p, "front_r")
    front_m = replace(front_m, edges=tuple(replace(e, label=e.label.replace("_p", "_m")) for e in front_m.edges),
                      placement=Placement("torso", dict(params, arc=(theta0, mid + half_arc))))
    if w == 0.0:
        return front_p, None, front_m
    double = closure == "double_breasted"
    top = lapel.break_y_m - TOP_BUTTON_BELOW_BREAK_M
    placket = panel("placket", [(-w, y_hem), (w, y_hem), (w, lapel.break_y_m), (-w, lapel.break_y_m)],
                    ["hem", "edge_p", LAPEL_OPENING, "edge_m"],
                    Placement("torso", dict(params, arc=(mid + half_arc, mid - half_arc))))
    at = button_positions(top, y_hem + 0.09, buttons, double)
    placket = replace(placket, buttons=tuple(Button(u, v) for u, v in at),
                      mesh_scale=1.0 if double else PLACKET_MESH_SCALE)
    return front_p, placket, front_m


def _lapel_outline(foot: np.ndarray, gorge: np.ndarray, lapel: LapelCut):
    """Corners and the outer edge's controls of the +U lapel, in the front's pattern space: unfolded, it fills the
    front's cut-away above the break point (to the left of the roll line run upwards)."""
    style = LAPEL_STYLES[lapel.style]
    run = float(np.linalg.norm(gorge - foot))
    along = (gorge - foot) / run
    across = np.array([-along[1], along[0]])
    point = foot + (run + style.point_rise_m) * along + lapel.width_m * across
    leave = np.radians(BREAK_LEAVE_DEG)
    # the outer edge leaves the break point at BREAK_LEAVE_DEG and bellies slightly before the point
    near_foot = foot + 0.45 * run * (np.cos(leave) * along + np.sin(leave) * across)
    near_point = point - 0.25 * run * along + 0.02 * across
    return [tuple(foot), tuple(gorge), tuple(point)], (tuple(near_point), tuple(near_foot))


def lapel_panels(front_l: PatternPanel, front_r: PatternPanel, lapel: LapelCut) -> tuple[PatternPanel, PatternPanel]:
    """(lapel_l, lapel_r): each sewn along its front's roll line (``join``, break point to gorge point), its top
    edge (gorge point to the lapel's point) and outer edge (point to break point) open."""
    roll = front_l.edges[[e.label for e in front_l.edges].index("roll_p")]
    gorge, foot = front_l.corners_m[roll.start], front_l.corners_m[roll.end]
    corners, outer = _lapel_outline(foot, gorge, lapel)
    left = panel("lapel_l", corners, ["join", LAPEL_OPENING, LAPEL_OPENING],
                 Placement("lapel", {"host": front_l.name}), {2: outer})
    left = replace(left, mesh_scale=LAPEL_MESH_SCALE)
    right = mirrored(left, "lapel_r")
    right = replace(right, placement=Placement("lapel", {"host": front_r.name}), mesh_scale=LAPEL_MESH_SCALE)
    return left, right


def fall_collar(lapel: LapelCut, neck_loop: list[tuple[PatternPanel, str]]) -> PatternPanel:
    """The collar sewn to ``neck_loop`` (gorge point to gorge point round the back: a front's neck edge, the back's
    two, the other front's), laid turned down (pipeline.pattern.turn).

    Its seam (``join_0`` .. ``join_3``, left to right over the top) is a straight stretch along each front, an arc of
    ``FALL_COLLAR_BACK_TURN`` round the back neck (centred on the pattern origin), and turns ``SHOULDER_TURN_DEG``
    more at each side neck point, where the outer edge fans round the corner; the outer edge runs the collar's depth
    outside the seam, the ends from the seam's ends out to it, slanted back by the style's cut-back (the collar's
    side of the notch)."""
    lengths = [_length(p, label) for p, label in reversed(neck_loop)]
    if len(lengths) != 4:
        raise ValueError(f"fall collar: expected a neckline of 4 edges (front, back, back, front), got {len(lengths)}")
    depth, cutback = lapel.collar_height_m, LAPEL_STYLES[lapel.style].collar_cutback_m
    turn, corner = 2.0 * np.pi * FALL_COLLAR_BACK_TURN, np.radians(SHOULDER_TURN_DEG)
    r = (lengths[1] + lengths[2]) / turn
    a_left = np.pi / 2 + turn / 2
    a_mid, a_right = a_left - lengths[1] / r, a_left - turn
    at = lambda radius, a: radius * np.array([np.cos(a), np.sin(a)])
    # the seam runs clockwise round the origin; at angle a its direction is (sin a, -cos a), its outside at(1, a)
    heading = lambda a: np.array([np.sin(a), -np.cos(a)])
    knee_l, knee_r = at(r, a_left), at(r, a_right)
    leg_l, leg_r = a_left + corner, a_right - corner  # the fronts' stretches, as angles of their outside normals
    start = knee_l - lengths[0] * heading(leg_l)
    end = knee_r + lengths[3] * heading(leg_r)
    fan_r = np.linspace(leg_r, a_right, SHOULDER_FAN_PIECES + 1)
    fan_l = np.linspace(a_left, leg_l, SHOULDER_FAN_PIECES + 1)
    back = np.linspace(a_right, a_left, BACK_ARC_PIECES + 1)
    corners = [start, knee_l, at(r, a_mid), knee_r, end, end + depth * at(1.0, leg_r) - cutback * heading(leg_r)]
    outer = [knee_r + at(depth, a) for a in fan_r] + [at(r + depth, a) for a in back[1:]]
    outer += [knee_l + at(depth, a) for a in fan_l[1:]]
    corners += outer + [start + depth * at(1.0, leg_l) + cutback * heading(leg_l)]
    labels = [f"join_{k}" for k in range(4)] + [LAPEL_OPENING] * (len(corners) - 4)
    controls = {1: arc_edge(r, a_left, a_mid), 2: arc_edge(r, a_mid, a_right)}
    first = 6  # the outer edge's first arc piece (round the right side neck point) leaves corner 6
    arcs = [(knee_r, depth, fan_r), (np.zeros(2), r + depth, back), (knee_l, depth, fan_l)]
    k = first
    for centre, radius, angles in arcs:
        for a, b in zip(angles[:-1], angles[1:]):
            controls[k] = tuple(tuple(np.asarray(c) + centre) for c in arc_edge(radius, a, b))
            k += 1
    return panel("collar", [tuple(c) for c in corners], labels, Placement("fall", {}), controls)


def _length(p: PatternPanel, label: str) -> float:
    return p.edge_length_m([e.label for e in p.edges].index(label))


def lapel_stitches(front_l: PatternPanel, front_r: PatternPanel, lapels: tuple[PatternPanel, PatternPanel],
                   collar: PatternPanel, neck_loop: list[tuple[PatternPanel, str]]) -> tuple[PatternStitch, ...]:
    lapel_l, lapel_r = lapels
    return (stitch(front_l, "roll_p", lapel_l, "join"), stitch(front_r, "roll_m", lapel_r, "join"),
            *collar_stitches(collar, neck_loop))
