"""Tops: a bodice (front and back, or two fronts for an open front), set-in sleeves, and the garments built of
them. Pattern V is world height on the body the pattern is cut for; +U on the front runs to the body's left.

Edge suffixes name the panel side, not the body side: ``_p`` is the panel's +U end, ``_m`` its -U end. On a front
panel +U is the body's left; on a back panel -U is.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.pattern.library.common import BACK_ARC, FRONT_ARC, panel, stitch
from pipeline.pattern.model import PatternPanel, PatternStitch, Placement


ACROSS_INSET_M = 0.035
"""How far inside the chest width and the shoulder point the armhole's curve reaches (across-front / -back)."""


@dataclass(frozen=True)
class BodiceCut:
    """A bodice's numbers (metres; heights above the floor)."""

    hem_y_m: float
    armpit_seam_y_m: float
    """Where the side seam meets the armhole (below the body's armpit by the armhole's ease)."""
    shoulder_y_m: float
    """Height of the shoulder point (where the shoulder seam meets the armhole)."""
    neck_y_m: float
    """Height of the side neck point."""
    chest_half_m: float
    """Half the garment's width across the chest, on one panel (a quarter of the chest girth with ease)."""
    hem_half_m: float
    shoulder_x_m: float
    """Half the distance between the shoulder points."""
    neck_x_m: float
    """Half the neckline's width at the side neck points."""
    front_neck_drop_m: float
    back_neck_drop_m: float = 0.02
    neckline: str = "crew"
    """``crew``, ``scoop`` (curved), ``v`` (straight to the centre front), ``square``, ``boat``."""
    max_abs_x_m: float = 0.2
    """Torso slabs used for placement leave out body points past this |x| (the arms)."""
    waist_y_m: float | None = None
    waist_half_m: float | None = None
    """A fitted top's side seams curve in to this half width at ``waist_y_m`` between the hem and the underarm
    (None: straight side seams)."""


def side_seam_control(cut: BodiceCut) -> tuple[tuple[float, float], ...]:
    """Controls of the +U side seam (hem to underarm): a cubic whose midpoint lies at the waist's half width when
    the cut is shaped and the waist lies between the hem and the underarm, else none (straight)."""
    if cut.waist_half_m is None or cut.waist_y_m is None:
        return ()
    if not cut.hem_y_m + 0.05 < cut.waist_y_m < cut.armpit_seam_y_m - 0.05:
        return ()
    # B(1/2) = (p0 + 3 c1 + 3 c2 + p3) / 8 with both controls at one width: that width puts the midpoint on the waist
    x_c = (8.0 * cut.waist_half_m - cut.hem_half_m - cut.chest_half_m) / 6.0
    reach = 0.25 * (cut.armpit_seam_y_m - cut.hem_y_m)
    y_mid = cut.waist_y_m
    return ((x_c, y_mid - reach), (x_c, y_mid + reach))


def bodice_panel(name: str, cut: BodiceCut, front: bool, half: str | None = None) -> PatternPanel:
    """The front or back of a bodice, whole (``half`` None) or one side of an open front (``"p"``: the +U half,
    the body's left; ``"m"``: the -U half)."""
    drop = cut.front_neck_drop_m if front else cut.back_neck_drop_m
    w_hem, w_c, x_sp, x_np = cut.hem_half_m, cut.chest_half_m, cut.shoulder_x_m, cut.neck_x_m
    y_hem, y_as, y_sp, y_np = cut.hem_y_m, cut.armpit_seam_y_m, cut.shoulder_y_m, cut.neck_y_m
    y_cf = y_np - drop
    # the armhole scoops in from the underarm (leaving it level) to the across-chest width, then up to the
    # shoulder point: placed around the torso, that inward curve is what opens the armhole into a loop
    x_across = min(x_sp, w_c) - ACROSS_INSET_M
    arm_ctrl_p = ((x_across + 0.3 * (w_c - x_across), y_as), (x_across, y_as + 0.55 * (y_sp - y_as)))
    neck_ctrl_p = _neck_control(cut.neckline, x_np, y_np, y_cf)
    right = [(-w_hem, y_hem), (w_hem, y_hem), (w_c, y_as), (x_sp, y_sp), (x_np, y_np), (0.0, y_cf)]
    labels = ["hem", "side_p", "armhole_p", "shoulder_p", "neck_p"]
    controls = {2: arm_ctrl_p}
    side_ctrl_p = side_seam_control(cut)
    if side_ctrl_p:
        controls[1] = side_ctrl_p
        controls[8] = tuple((-u, v) for u, v in reversed(side_ctrl_p))
    if neck_ctrl_p:
        controls[4] = neck_ctrl_p
    # mirror the +U side onto -U
    left = [(-x_np, y_np), (-x_sp, y_sp), (-w_c, y_as)]
    labels += ["neck_m", "shoulder_m", "armhole_m", "side_m"]
    if neck_ctrl_p:
        controls[5] = tuple((-u, v) for u, v in reversed(neck_ctrl_p))
    controls[7] = tuple((-u, v) for u, v in reversed(arm_ctrl_p))
    corners = right + left
    arc = FRONT_ARC if front else BACK_ARC
    placement = {"arc": arc, "top_v_m": y_as, "max_abs_x_m": cut.max_abs_x_m, "ring": "torso"}
    if half is None:
        return panel(name, corners, labels, Placement("torso", placement), controls)
    return _half(name, corners, labels, controls, half, placement)


def _neck_control(neckline: str, x_np: float, y_np: float, y_cf: float) -> tuple[tuple[float, float], ...]:
    if neckline == "v":
        return ()
    if neckline == "square":
        return ((x_np, y_cf),)
    if neckline == "boat":
        return ((0.6 * x_np, y_cf),)
    # crew and scoop: a quarter-ellipse-like bowl (a cubic through the side neck point and the centre front)
    return ((x_np, y_np - 0.55 * (y_np - y_cf)), (0.55 * x_np, y_cf))


def _half(name, corners, labels, controls, half, placement) -> PatternPanel:
    """One side of an open-front bodice: the +U half gets corners from the centre-front hem to the centre-front
    neck; its centre-front edge is the opening ``front``."""
    cf_hem = (0.0, corners[0][1])
    cf_neck = corners[5]
    theta0, theta1 = placement["arc"]
    mid = 0.5 * (theta0 + theta1)
    if half == "p":
        pts = [cf_hem, corners[1], corners[2], corners[3], corners[4], cf_neck]
        lab = ["hem", "side_p", "armhole_p", "shoulder_p", "neck_p", "front"]
        ctl = {1: controls.get(1, ()), 2: controls.get(2, ()), 4: controls.get(4, ())}
        arc = (mid, theta1)
    else:
        pts = [corners[0], cf_hem, cf_neck, corners[6], corners[7], corners[8]]
        lab = ["hem", "front", "neck_m", "shoulder_m", "armhole_m", "side_m"]
        ctl = {2: controls.get(5, ()), 4: controls.get(7, ()), 5: controls.get(8, ())}
        arc = (theta0, mid)
    ctl = {k: v for k, v in ctl.items() if v}
    return panel(name, pts, lab, Placement("torso", dict(placement, arc=arc)), ctl)


@dataclass(frozen=True)
class SleeveCut:
    length_m: float
    """Underarm seam length, cuff to armpit."""
    cap_height_m: float
    bicep_m: float
    """Sleeve width (circumference) at the underarm."""
    cuff_m: float


def sleeve_panel(name: str, cut: SleeveCut, limb: str) -> PatternPanel:
    """A set-in sleeve: cuff at V = 0, underarm at V = length, cap peak above; its +U half of the cap faces the
    body's back on the left arm and the front on the right arm (the panel's outside faces out)."""
    wb, wc, length, cap = 0.5 * cut.bicep_m, 0.5 * cut.cuff_m, cut.length_m, cut.cap_height_m
    corners = [(-wc, 0.0), (wc, 0.0), (wb, length), (0.0, length + cap), (-wb, length)]
    labels = ["cuff", "seam_p", "cap_p", "cap_m", "seam_m"]
    controls = {2: ((0.55 * wb, length + 0.95 * cap),), 3: ((-0.55 * wb, length + 0.95 * cap),)}
    placement = Placement(
        "limb",
        {"limb": limb, "arc": (-np.pi, np.pi), "axis_v_m": length + cap, "top_v_m": length,
         "min_radius_m": 0.055},
    )
    return panel(name, corners, labels, placement, controls)


def sleeve_stitches(front: PatternPanel | tuple[PatternPanel, PatternPanel], back: PatternPanel,
                    sleeve_l: PatternPanel, sleeve_r: PatternPanel) -> tuple[PatternStitch, ...]:
    """Each sleeve's underarm seam and its cap to the armholes (left: front +U side, back -U side)."""
    front_p, front_m = front if isinstance(front, tuple) else (front, front)
    return (
        stitch(sleeve_l, "seam_p", sleeve_l, "seam_m"),
        stitch(sleeve_r, "seam_p", sleeve_r, "seam_m"),
        stitch(front_p, "armhole_p", sleeve_l, "cap_m"),
        stitch(back, "armhole_m", sleeve_l, "cap_p"),
        stitch(front_m, "armhole_m", sleeve_r, "cap_p"),
        stitch(back, "armhole_p", sleeve_r, "cap_m"),
    )


def bodice_stitches(front: PatternPanel | tuple[PatternPanel, PatternPanel], back: PatternPanel) -> tuple[PatternStitch, ...]:
    """Shoulder and side seams (the front's +U side meets the back's -U side, both on the body's left)."""
    front_p, front_m = front if isinstance(front, tuple) else (front, front)
    return (
        stitch(front_p, "shoulder_p", back, "shoulder_m"),
        stitch(front_m, "shoulder_m", back, "shoulder_p"),
        stitch(front_p, "side_p", back, "side_m"),
        stitch(front_m, "side_m", back, "side_p"),
    )


CAP_EASE = 1.04
"""A sleeve cap is cut this much longer than the armhole it is set into (eased in, as sleeves are)."""


def fitted_sleeve(cut: SleeveCut, armhole_m: float) -> SleeveCut:
    """``cut`` with the cap height (and, if the armhole is too small for the bicep, the bicep) set so each half of
    the cap is ``CAP_EASE`` x the armhole edge it is sewn to."""
    from dataclasses import replace

    target = CAP_EASE * armhole_m
    bicep = min(cut.bicep_m, 2.0 * 0.92 * target)
    lo, hi = 0.01, 0.3
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        trial = sleeve_panel("trial", replace(cut, cap_height_m=mid, bicep_m=bicep), "arm_l")
        if trial.edge_length_m(2) < target:
            lo = mid
        else:
            hi = mid
    return replace(cut, cap_height_m=0.5 * (lo + hi), bicep_m=bicep)
