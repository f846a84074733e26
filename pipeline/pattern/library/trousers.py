"""Trousers and shorts: a front and a back panel per leg (seat above the crotch, leg below) and a waistband.
Pattern V is world height; the left panels are drafted, the right ones are their mirror images."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from pipeline.pattern.library.common import BACK_ARC, FRONT_ARC, mirrored, panel, stitch
from pipeline.pattern.library.skirt import WAISTBAND_HEIGHT_M, band_panel, side_seams
from pipeline.pattern.model import Pattern, PatternPanel, Placement

CROTCH_EASE_M = 0.025
"""The crotch seam hangs this far below the body's crotch."""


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
    controls = {6: ((0.0, crotch + 0.25 * (seat - crotch)), (corners[7][0] * 0.55, crotch))}
    return panel(name, corners, labels, Placement("blend", {}), controls)


def _placement(cut: TrouserCut, leg: str, front: bool) -> Placement:
    """Seat on the torso ring above the crotch, leg ring below (see pipeline.pattern.place)."""
    left = leg == "leg_l"
    if front:
        torso_arc = (np.pi / 2, 0.0) if left else (np.pi, np.pi / 2)
        limb_arc = (-np.pi / 2, np.pi / 2)
    else:
        torso_arc = (0.0, -np.pi / 2) if left else (-np.pi / 2, -np.pi)
        limb_arc = (np.pi / 2, 3 * np.pi / 2)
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
    top = lambda p: p.edge_length_m([e.label for e in p.edges].index("top"))
    band_front = band_panel("band_front", 2 * top(front_l), cut.waist_y_m, FRONT_ARC, "band", [0.0])
    band_back = band_panel("band_back", 2 * top(back_l), cut.waist_y_m, BACK_ARC, "band", [0.0])
    stitches = (
        # outseams and inseams, per leg: the front panel's edges meet the back's of the same name
        *[stitch(f, e, b, e) for f, b in ((front_l, back_l), (front_r, back_r)) for e in ("out_low", "out_mid", "out_high", "inseam")],
        # centre front and centre back seams, through the crotch
        *[stitch(l, e, r, e) for l, r in ((front_l, front_r), (back_l, back_r)) for e in ("centre", "crotch")],
        stitch(band_front, "join_1", front_r, "top"), stitch(band_front, "join_0", front_l, "top"),
        stitch(band_back, "join_1", back_l, "top"), stitch(band_back, "join_0", back_r, "top"),
        *side_seams(band_front, band_back, ("side",)),
    )
    hems = {"front_l": "leg_l", "back_l": "leg_l", "front_r": "leg_r", "back_r": "leg_r"}
    panels = [band_front, band_back] + [
        replace(p, edges=tuple(replace(e, label=hems[p.name]) if e.label == "hem" else e for e in p.edges))
        for p in (front_l, back_l, front_r, back_r)
    ]
    return Pattern(kind, tuple(panels), stitches, dict(design or {}))
