"""Raglan sleeves: the sleeve's cap runs up in a diagonal seam from the underarm to the neckline, so the front and
back bodice are cut away along that seam (no shoulder seam, no armhole) and the sleeve's top is a stretch of the
neckline itself. One-piece sleeve, no shoulder dart: the knit or woven's ease takes the shoulder's curve, as on a
sweatshirt or a baseball tee.

The bodice keeps the set-in cut's numbers (pipeline.pattern.library.tops.BodiceCut); the raglan seam leaves the
set-in armhole's scoop at the underarm (so the sewn armhole opens round the arm) and meets the neckline
``RAGLAN_NECK_*_M`` in from the side neck point. The sleeve's two raglan edges are cut to the lengths of the
front's and the back's seams (the back's is longer: its neckline is higher), so it is not symmetric: the right
sleeve is the left one mirrored.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from pipeline.pattern.library.common import mirrored, panel, split_at_u, stitch
from pipeline.pattern.library.tops import ACROSS_INSET_M, BodiceCut, SleeveCut, bodice_panel
from pipeline.pattern.model import PatternPanel, PatternStitch, Placement

RAGLAN_NECK_FRONT_M = 0.035
"""How far in from the side neck point (pattern U) the front raglan seam meets the neckline."""
RAGLAN_NECK_BACK_M = 0.03
RAGLAN_BOW = 0.12
"""The sleeve's raglan edges bow out by this fraction of their height (the cap's round over the shoulder
joint); the bodice's edges scoop in at the underarm as a set-in armhole does."""


def raglan_bodice_panel(name: str, cut: BodiceCut, front: bool) -> PatternPanel:
    """A whole front or back whose raglan seams (``raglan_p`` / ``raglan_m``) run from the side seam's top to
    the neckline; the neck edges are the set-in neckline's curve from there to the centre."""
    whole = bodice_panel(name, cut, front)
    inset = RAGLAN_NECK_FRONT_M if front else RAGLAN_NECK_BACK_M
    _, (u_r, y_r), tail = split_at_u(whole, "neck_p", cut.neck_x_m - inset)
    w_hem, w_c, y_hem, y_as = cut.hem_half_m, cut.chest_half_m, cut.hem_y_m, cut.armpit_seam_y_m
    y_cf = float(whole.corners_m[5, 1])
    x_across = min(cut.shoulder_x_m, w_c) - ACROSS_INSET_M
    # level out of the underarm, in to the across-chest width, then a straight run up to the neck
    raglan_p = ((x_across + 0.3 * (w_c - x_across), y_as), (x_across, y_as + 0.4 * (y_r - y_as)))
    corners = [(-w_hem, y_hem), (w_hem, y_hem), (w_c, y_as), (u_r, y_r), (0.0, y_cf), (-u_r, y_r), (-w_c, y_as)]
    labels = ["hem", "side_p", "raglan_p", "neck_p", "neck_m", "raglan_m", "side_m"]
    controls = {2: raglan_p, 5: tuple((-u, v) for u, v in reversed(raglan_p))}
    if tail:
        controls[3] = tail
        controls[4] = tuple((-u, v) for u, v in reversed(tail))
    return panel(name, corners, labels, whole.placement, controls)


def edge_length_m(p: PatternPanel, label: str) -> float:
    return p.edge_length_m([e.label for e in p.edges].index(label))


def raglan_sleeve_panel(name: str, cut: SleeveCut, neck_front_m: float, neck_back_m: float, rise_front_m: float,
            rise_back_m: float, limb: str) -> PatternPanel:
    """The left sleeve: cuff at V = 0, underarm at V = length; its -U raglan edge (``raglan_front``) meets the
    front, its +U one (``raglan_back``) the back, and the top between them is the ``neck``."""
    wb, wc, length = 0.5 * cut.bicep_m, 0.5 * cut.cuff_m, cut.length_m
    top_b, top_f = (neck_back_m, length + rise_back_m), (-neck_front_m, length + rise_front_m)
    corners = [(-wc, 0.0), (wc, 0.0), (wb, length), top_b, top_f, (-wb, length)]
    labels = ["cuff", "seam_p", "raglan_back", "neck", "raglan_front", "seam_m"]

    def bow(a, b):
        mid_u, mid_v = 0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])
        out = RAGLAN_BOW * abs(b[1] - a[1])
        return ((mid_u + out * (1 if a[0] > 0 else -1), mid_v + 0.5 * out),)

    controls = {2: bow((wb, length), top_b), 4: bow((-wb, length), top_f)}
    placement = Placement(
        "limb",
        {"limb": limb, "arc": (-np.pi, np.pi), "axis_v_m": length + cut.cap_height_m,
         "top_v_m": length, "min_radius_m": 0.055, "past_joint": "neck"},
    )
    return panel(name, corners, labels, placement, controls)


def rise_for(cut: SleeveCut, target_m: float, front: bool, neck_front_m: float, neck_back_m: float) -> float:
    """The height above the underarm of one raglan edge's top corner that makes that edge ``target_m`` long (each
    edge's shape depends on its own two corners only)."""
    lo, hi = 0.02, 0.6
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        trial = raglan_sleeve_panel("trial", cut, neck_front_m, neck_back_m, mid, mid, "arm_l")
        if edge_length_m(trial, "raglan_front" if front else "raglan_back") < target_m:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def raglan_sleeves(cut: SleeveCut, bodice: BodiceCut, front: PatternPanel,
                   back: PatternPanel) -> tuple[PatternPanel, PatternPanel]:
    """(left, right) sleeves fitted to the raglan bodice's seams: each raglan edge the length of the seam it is
    sewn to, the top as wide as the neckline the bodice gave up to it (so the neck opening keeps its length)."""
    neck_front = edge_length_m(bodice_panel("f", bodice, True), "neck_p") - edge_length_m(front, "neck_p")
    neck_back = edge_length_m(bodice_panel("b", bodice, False), "neck_p") - edge_length_m(back, "neck_p")
    rise_f = rise_for(cut, edge_length_m(front, "raglan_p"), True, neck_front, neck_back)
    rise_b = rise_for(cut, edge_length_m(back, "raglan_m"), False, neck_front, neck_back)
    left = raglan_sleeve_panel("sleeve_l", cut, neck_front, neck_back, rise_f, rise_b, "arm_l")
    right = mirrored(left, "sleeve_r")
    right = replace(right, placement=Placement("limb", dict(left.placement.params, limb="arm_r")))
    return left, right


def raglan_stitches(front: PatternPanel, back: PatternPanel, sleeve_l: PatternPanel,
                    sleeve_r: PatternPanel) -> tuple[PatternStitch, ...]:
    """Side seams, each sleeve's underarm seam, and the four raglan seams (the front's +U side and the back's -U
    side are the body's left)."""
    return (
        stitch(front, "side_p", back, "side_m"),
        stitch(front, "side_m", back, "side_p"),
        stitch(sleeve_l, "seam_p", sleeve_l, "seam_m"),
        stitch(sleeve_r, "seam_p", sleeve_r, "seam_m"),
        stitch(front, "raglan_p", sleeve_l, "raglan_front"),
        stitch(back, "raglan_m", sleeve_l, "raglan_back"),
        stitch(front, "raglan_m", sleeve_r, "raglan_front"),
        stitch(back, "raglan_p", sleeve_r, "raglan_back"),
    )
