"""Trousers and shorts: a front and a back panel per leg (seat above the crotch, leg below) and a waistband.
Pattern V is world height; the left panels are drafted, the right ones are their mirror images."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from pipeline.pattern.library.common import BACK_ARC, FRONT_ARC, mirrored, panel, relabel, stitch
from pipeline.pattern.library.skirt import WAISTBAND_HEIGHT_M, band_panel, side_seams
from pipeline.pattern.model import Pattern, PatternPanel, Placement

CROTCH_EASE_M = 0.025
"""The crotch seam hangs this far below the body's crotch."""
YOKE_DROP_M = (0.07, 0.035)
"""A jeans back yoke's depth below the waistband seam at the centre back and at the outseam (its seam slants up
to the side, as a real yoke's does)."""
SCOOP_M = (0.09, 0.08)
"""A jeans front scoop pocket's mouth: how far along the waistband seam from the outseam it starts, and how far
down the outseam it ends."""
FACING_STANDOFF_M = -0.006
"""The pocket facing under a scoop starts this far inside the front panel (towards the body)."""


@dataclass(frozen=True)
class TrouserCut:
    waist_y_m: float
    hip_y_m: float
    crotch_y_m: float
    """Body crotch height."""
    hem_y_m: float
    waist_girth_m: float
    hip_girth_m: float
    thigh_girth_m: float
    """Garment girth of one leg just below the crotch."""
    hem_girth_m: float
    """Garment girth of one leg at the hem."""
    hip_joint_y_m: float
    back_share: float = 0.55
    """The back panels' share of the hip girth (wider than the front's: the back covers the seat); a jumpsuit
    cuts both halves alike, so its bodice's front and back meet equal waistband halves."""
    outseam_shift_m: float = 0.0
    """From the crotch line down the outseam is moved this far round the leg towards the back (the front panel
    that much wider, the back that much narrower): cargo trousers, so the pocket sewn onto the front panel sits
    on the side of the thigh."""
    yoke: bool = False
    """Jeans: the back's top is cut off as a yoke of its own (``YOKE_DROP_M``), sewn to the back below it, the
    front's outseam above the yoke's side point and the other yoke at the centre back."""
    scoop: bool = False
    """Jeans (with ``yoke``): each front's top outer corner is cut away in a curve, the mouth of a front pocket;
    a pocket facing (its own panel, the pocket's inside) fills the corner under it, sewn to the band and the
    outseam (the back below the yoke, and the yoke)."""


def _leg_half(name: str, cut: TrouserCut, front: bool) -> PatternPanel:
    """The left leg's front (``front``) or back panel, drafted with the centre seam at U = 0 and the outseam at
    +U for the front; the back is drafted the same way and mirrored so its outline stays counter-clockwise."""
    top = cut.waist_y_m - WAISTBAND_HEIGHT_M
    crotch = cut.crotch_y_m - CROTCH_EASE_M
    share = 1.0 - cut.back_share if front else cut.back_share
    w_hip = 0.5 * cut.hip_girth_m * share
    # the side seam takes the same share of the hip-to-waist shaping on front and back, so both sides of the
    # seam are the same length (the back's extra width is at the centre back)
    w_top = w_hip - 0.25 * (cut.hip_girth_m - cut.waist_girth_m)
    thigh = cut.thigh_girth_m * share
    hip = min(cut.hip_y_m, top - 0.04)
    # the leg at the crotch line spans the thigh share from just inside the hip line; it narrows to the hem by
    # the same amount on both seams of both panels, so outseams and inseams meet seams of their own length
    x_out = w_hip - 0.01
    x_in = x_out - thigh
    narrowing = 0.25 * (cut.thigh_girth_m - cut.hem_girth_m)
    seat = crotch + 0.55 * (hip - crotch)
    corners = [
        (x_in + narrowing, cut.hem_y_m),       # inseam hem
        (x_out - narrowing, cut.hem_y_m),      # outseam hem
        (x_out, crotch),                       # outseam at the crotch line
        (w_hip, hip),
        (w_top, top),
        (0.0, top),                            # centre front / back at the waist
        (0.0, seat),
        (x_in, crotch),                        # crotch point
    ]
    labels = ["hem", "out_low", "out_mid", "out_high", "top", "centre", "crotch", "inseam"]
    if cut.outseam_shift_m:
        # the outseam from the crotch line down moves by the same amount on both panels (out on the front, in on
        # the back), from the hip corner (its edge to the crotch line slants back): with the crotch line's corner
        # straight under the hip corner, the two panels' slanted edges mirror each other and keep one length
        shift = cut.outseam_shift_m if front else -cut.outseam_shift_m
        corners[1] = (w_hip - narrowing + shift, cut.hem_y_m)
        corners[2] = (w_hip + shift, crotch)
    if cut.yoke:
        # the outseam's top edge is split where the yoke's seam meets it (on the front too: it is sewn to the
        # back there and to the yoke above); the back loses its corner above the yoke's seam
        side = _yoke_side_point(cut, w_hip, w_top, hip, top)
        corners.insert(4, side)
        labels.insert(4, "out_yoke")
        if not front:
            corners[5:7] = [(0.0, top - YOKE_DROP_M[0])]
            labels[4:6] = ["yoke"]
    controls: dict[int, tuple] = {}
    if cut.scoop:
        # the front's outseam ends at the scoop's foot (the facing is sewn above it); the back's outseam edge is
        # split there, the facing's side meeting the part above
        foot, mouth = _scoop_points(cut, w_hip, w_top, hip, top)
        if front:
            corners[4:6] = [foot, mouth]
            labels[4] = "scoop"
            controls[4] = ((mouth[0], foot[1]),)  # the J of a jeans pocket: in along the hip, then up
        else:
            corners.insert(4, (_on_outseam(w_hip, w_top, hip, top, foot[1]), foot[1]))
            labels.insert(4, "out_scoop")
    # the crotch curve is the panel's last edge but one, into its last corner (the crotch point)
    controls[len(corners) - 2] = ((0.0, crotch + 0.25 * (seat - crotch)), (corners[-1][0] * 0.55, crotch))
    return panel(name, corners, labels, Placement("blend", {}), controls)


def _on_outseam(w_hip: float, w_top: float, hip: float, top: float, v: float) -> float:
    """U of the outseam's straight top edge (hip corner to waist corner) at height ``v``."""
    return w_hip + (v - hip) / (top - hip) * (w_top - w_hip)


def _yoke_side_point(cut: TrouserCut, w_hip: float, w_top: float, hip: float, top: float) -> tuple[float, float]:
    """Where the yoke's seam meets the outseam's top edge."""
    v = top - YOKE_DROP_M[1]
    return (_on_outseam(w_hip, w_top, hip, top, v), v)


def _scoop_points(cut: TrouserCut, w_hip: float, w_top: float, hip: float, top: float
                  ) -> tuple[tuple[float, float], tuple[float, float]]:
    """The scoop's foot on the outseam (above the hip corner) and its mouth's end on the waistband seam."""
    v = top - min(SCOOP_M[1], 0.8 * (top - hip))
    return (_on_outseam(w_hip, w_top, hip, top, v), v), (w_top - SCOOP_M[0], top)


def _pocket_facing(name: str, cut: TrouserCut) -> PatternPanel:
    """The left front's pocket facing, in the front's pattern space: from the scoop's foot up the outseam (the
    back's part, then the yoke's), along the waistband seam to the mouth's end, and back down under the scoop
    (its free edge, deeper than the scoop: the pocket's inside)."""
    top = cut.waist_y_m - WAISTBAND_HEIGHT_M
    w_hip = 0.5 * cut.hip_girth_m * (1.0 - cut.back_share)
    w_top = w_hip - 0.25 * (cut.hip_girth_m - cut.waist_girth_m)
    hip = min(cut.hip_y_m, top - 0.04)
    foot, mouth = _scoop_points(cut, w_hip, w_top, hip, top)
    side = _yoke_side_point(cut, w_hip, w_top, hip, top)
    depth = top - foot[1]
    bag = ((mouth[0] - 0.015, foot[1] - 0.3 * depth), (foot[0] - 0.03, foot[1] - 0.35 * depth))
    return panel(name, [foot, side, (w_top, top), mouth], ["out_scoop", "out_yoke", "top", "scoop"],
                 Placement("blend", {}), {3: bag})


def _back_yoke(name: str, cut: TrouserCut) -> PatternPanel:
    """The left back yoke, drafted as the back is (centre at U = 0, outseam at +U; mirrored by the caller)."""
    top = cut.waist_y_m - WAISTBAND_HEIGHT_M
    w_hip = 0.5 * cut.hip_girth_m * cut.back_share
    w_top = w_hip - 0.25 * (cut.hip_girth_m - cut.waist_girth_m)
    hip = min(cut.hip_y_m, top - 0.04)
    side = _yoke_side_point(cut, w_hip, w_top, hip, top)
    return panel(name, [side, (w_top, top), (0.0, top), (0.0, top - YOKE_DROP_M[0])],
                 ["out_yoke", "top", "centre_yoke", "yoke"], Placement("blend", {}))


def _placement(cut: TrouserCut, leg: str, front: bool) -> Placement:
    """Seat on the torso ring above the crotch, leg ring below (see pipeline.pattern.place)."""
    left = leg == "leg_l"
    # angle 0 is the leg's front and +pi/2 the +X side (the left leg's outside, the right leg's inside); a shifted
    # outseam (cargo) is laid its share of the thigh's girth further round towards the back (angle pi)
    shift = 2 * np.pi * cut.outseam_shift_m / cut.thigh_girth_m
    if front:
        torso_arc = (np.pi / 2, 0.0) if left else (np.pi, np.pi / 2)
        limb_arc = (-np.pi / 2, np.pi / 2 + shift) if left else (-np.pi / 2 - shift, np.pi / 2)
    else:
        torso_arc = (0.0, -np.pi / 2) if left else (-np.pi / 2, -np.pi)
        limb_arc = (np.pi / 2 + shift, 3 * np.pi / 2) if left else (np.pi / 2, 3 * np.pi / 2 - shift)
    crotch = cut.crotch_y_m - CROTCH_EASE_M
    return Placement("blend", {
        "torso": {"arc": torso_arc, "ring": "torso", "max_abs_x_m": 0.3},
        "limb": {"limb": leg, "arc": limb_arc, "axis_v_m": cut.hip_joint_y_m, "ref_dir": (0.0, 0.0, 1.0),
                 "min_radius_m": 0.07},
        "blend_v_m": (crotch - 0.03, crotch + 0.08),
    })


def trouser_pattern(cut: TrouserCut, kind: str = "trousers", design: dict | None = None) -> Pattern:
    front_l = _leg_half("front_l", cut, True)
    back_l = mirrored(_leg_half("back_l", cut, False), "back_l")
    front_r = mirrored(front_l, "front_r")
    back_r = mirrored(back_l, "back_r")
    front_l, front_r = (replace(p, placement=_placement(cut, leg, True)) for p, leg in ((front_l, "leg_l"), (front_r, "leg_r")))
    back_l, back_r = (replace(p, placement=_placement(cut, leg, False)) for p, leg in ((back_l, "leg_l"), (back_r, "leg_r")))
    yokes: tuple[PatternPanel, ...] = ()
    if cut.yoke:
        yoke_l = mirrored(_back_yoke("yoke_l", cut), "yoke_l")
        yoke_r = mirrored(yoke_l, "yoke_r")
        yokes = (_spanned_with(yoke_l, back_l, back_l), _spanned_with(yoke_r, back_r, back_r))
        back_l, back_r = _spanned_with(back_l, back_l, yoke_l), _spanned_with(back_r, back_r, yoke_r)
    facings: tuple[PatternPanel, ...] = ()
    if cut.scoop:
        facing_l = _pocket_facing("pocket_front_l", cut)
        facing_r = mirrored(facing_l, "pocket_front_r")
        facings = tuple(_spanned_with(f, p, p, FACING_STANDOFF_M) for f, p in ((facing_l, front_l), (facing_r, front_r)))
        front_l, front_r = _spanned_with(front_l, front_l, facing_l), _spanned_with(front_r, front_r, facing_r)
    tops_back = yokes or (back_l, back_r)
    top = lambda p: p.edge_length_m([e.label for e in p.edges].index("top"))
    band_front = band_panel("band_front", 2 * top(front_l), cut.waist_y_m, FRONT_ARC, "band", [0.0])
    if facings:
        # the band's front half: facing_r, front_r, front_l, facing_l from its left (join_3) to its right (join_0)
        half = top(front_l) + top(facings[0])
        band_front = band_panel("band_front", 2 * half, cut.waist_y_m, FRONT_ARC, "band",
                                [-top(front_l), 0.0, top(front_l)])
    band_back = band_panel("band_back", 2 * top(tops_back[0]), cut.waist_y_m, BACK_ARC, "band", [0.0])
    outseam = ("out_low", "out_mid", "out_high", "inseam")
    stitches = [
        # outseams and inseams, per leg: the front panel's edges meet the back's of the same name
        *[stitch(f, e, b, e) for f, b in ((front_l, back_l), (front_r, back_r)) for e in outseam],
        # centre front and centre back seams, through the crotch
        *[stitch(l, e, r, e) for l, r in ((front_l, front_r), (back_l, back_r)) for e in ("centre", "crotch")],
        *((stitch(band_front, "join_2", front_r, "top"), stitch(band_front, "join_1", front_l, "top"),
           stitch(band_front, "join_3", facings[1], "top"), stitch(band_front, "join_0", facings[0], "top"))
          if facings else (stitch(band_front, "join_1", front_r, "top"), stitch(band_front, "join_0", front_l, "top"))),
        stitch(band_back, "join_1", tops_back[0], "top"), stitch(band_back, "join_0", tops_back[1], "top"),
        *side_seams(band_front, band_back, ("side",)),
    ]
    if facings:
        stitches += [stitch(f, "out_scoop", b, "out_scoop") for f, b in ((facings[0], back_l), (facings[1], back_r))]
    if yokes:
        # the yoke's side meets the front's outseam, or the pocket facing's where a scoop took the front's corner
        beside = facings or (front_l, front_r)
        stitches += [stitch(f, "out_yoke", y, "out_yoke") for f, y in ((beside[0], yokes[0]), (beside[1], yokes[1]))]
        stitches += [stitch(y, "yoke", b, "yoke") for y, b in ((yokes[0], back_l), (yokes[1], back_r))]
        stitches.append(stitch(yokes[0], "centre_yoke", yokes[1], "centre_yoke"))
    hems = {"front_l": "leg_l", "back_l": "leg_l", "front_r": "leg_r", "back_r": "leg_r"}
    panels = [band_front, band_back] + [
        replace(p, edges=tuple(replace(e, label=hems[p.name]) if e.label == "hem" else e for e in p.edges))
        for p in (front_l, back_l, front_r, back_r)
    ] + list(yokes) + list(facings)
    # a scoop's two free edges (the front's and its facing's) are one pocket mouth per side
    mouth = {"front_l": "pocket_front_l", "pocket_front_l": "pocket_front_l", "front_r": "pocket_front_r",
             "pocket_front_r": "pocket_front_r"}
    panels = [relabel(p, {"scoop": mouth[p.name]}) if p.name in mouth else p for p in panels]
    return Pattern(kind, tuple(panels), tuple(stitches), dict(design or {}))


def _spanned_with(p: PatternPanel, like: PatternPanel, partner: PatternPanel, standoff_m: float = 0.0) -> PatternPanel:
    """``p`` placed as ``like`` is, its torso rows laid over its and ``partner``'s joint extent (a yoke and the
    back under it share the rows their slanted seam crosses; a pocket facing lies under the front's scoop), and
    ``standoff_m`` off (negative: inside) the panels it shares them with."""
    params = {k: dict(v) if isinstance(v, dict) else v for k, v in like.placement.params.items()}
    params["torso"]["span_with"] = [partner.name]
    if standoff_m:
        params["torso"]["standoff_m"] = standoff_m
    return replace(p, placement=Placement("blend", params))
