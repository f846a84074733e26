"""Full skirts: circle and half-circle skirts cut as gores, gathered skirts (panels wider than the waistband they
are sewn to) and tiered skirts (each tier gathered onto the one above). Pattern V is world height, as for every
torso panel; the waistband is ``skirt.band_panel``'s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.pattern.library.common import BACK_ARC, FRONT_ARC, panel, stitch
from pipeline.pattern.library.skirt import WAISTBAND_HEIGHT_M, band_panel, side_seams
from pipeline.pattern.model import Pattern, PatternPanel, PatternStitch, Placement

GORES_PER_HALF = 4
"""A circle skirt is cut as 2 x this many gores: a gore's flare (its hem half-width minus its top half-width)
stays below its length, so it can be drafted as a panel with straight sides and a curved hem."""
CONE_DEG = {1.0: 20.0, 0.5: 30.0}
"""The cone a circle skirt's gores are hung on before they settle (by sweep): its slant keeps the fabric's length
and its girth takes part of the hem's; the rest starts as folds."""
GATHER_WAVE_M = 0.06
"""Fabric width per gather fold in the start shape (the cloth then gathers as it will)."""


@dataclass(frozen=True)
class FullSkirtCut:
    waist_y_m: float
    hem_y_m: float
    waist_girth_m: float
    """Garment girth at the waistband."""
    sweep: float = 1.0
    """Circle skirts: the fraction of a full circle the skirt's pattern spans (1 = full circle, 0.5 = half)."""
    gather: float = 1.0
    """Gathered skirts: the top edge's width over the band's (a tier's over the tier above)."""
    tiers: int = 1


def circle_skirt_pattern(cut: FullSkirtCut, kind: str) -> Pattern:
    """A circle (sweep 1) or half-circle (0.5) skirt: gores whose hem lengths add up to the circle's hem
    (2 pi (R + L) x sweep, with 2 pi R x sweep the waist), each gore's hem curved so its centre line and its
    sides are all the skirt's length (the hem hangs level)."""
    top = cut.waist_y_m - WAISTBAND_HEIGHT_M
    length = top - cut.hem_y_m
    n = 2 * GORES_PER_HALF
    radius = cut.waist_girth_m / (2 * np.pi * cut.sweep)
    w_top = 0.5 * cut.waist_girth_m / n
    w_hem = 0.5 * 2 * np.pi * cut.sweep * (radius + length) / n
    flare = w_hem - w_top
    side_drop = float(np.sqrt(max(length**2 - flare**2, (0.3 * length) ** 2)))
    hem_side, hem_centre = top - side_drop, top - length
    control = (0.0, 2.0 * hem_centre - hem_side)  # the quadratic's midpoint sits at the centre line's length
    gores = []
    for k in range(n):
        front = k < GORES_PER_HALF
        arc0, arc1 = FRONT_ARC if front else BACK_ARC
        j = k % GORES_PER_HALF
        arc = (arc0 + (arc1 - arc0) * j / GORES_PER_HALF, arc0 + (arc1 - arc0) * (j + 1) / GORES_PER_HALF)
        corners = [(-w_hem, hem_side), (w_hem, hem_side), (w_top, top), (-w_top, top)]
        gores.append(panel(f"gore_{k}", corners, ["hem", "side_l", "top", "side_r"],
                           Placement("torso", {"arc": arc, "max_abs_x_m": 0.3,
                                               "cone": {"deg": CONE_DEG.get(cut.sweep, 35.0), "wave_m": 0.1}}),
                           {0: (control,)}))
    return _banded(kind, gores, cut)


def _banded(kind: str, panels: list[PatternPanel], cut: FullSkirtCut, gather: float = 1.0,
            extra: tuple[PatternStitch, ...] = ()) -> Pattern:
    """Panels in ring order (front ones first, each's +U end meeting the next one's -U end), a waistband over
    them (its front half over the first half of the panels), the ring's seams and the band joins."""
    half = len(panels) // 2
    band_half = 0.5 * cut.waist_girth_m
    cuts = [(-0.5 + (k + 1) / half) * band_half for k in range(half - 1)]
    band_front = band_panel("band_front", band_half, cut.waist_y_m, FRONT_ARC, "band", cuts)
    band_back = band_panel("band_back", band_half, cut.waist_y_m, BACK_ARC, "band", cuts)
    stitches = list(side_seams(band_front, band_back, ("side",)))
    n = len(panels)
    for k in range(n):
        stitches.append(stitch(panels[k], "side_l", panels[(k + 1) % n], "side_r"))
    for k, p in enumerate(panels):
        band = band_front if k < half else band_back
        # the band's lower edge: join_<j> counted from the right, the ring's first panel at its left end
        stitches.append(stitch(band, f"join_{half - 1 - k % half}", p, "top", gather=gather))
    return Pattern(kind, (band_front, band_back, *panels), tuple(stitches) + extra)


def gathered_skirt_pattern(cut: FullSkirtCut, kind: str) -> Pattern:
    """A gathered (``tiers`` 1) or tiered skirt: each tier a front and a back rectangle, the first ``gather`` x
    as wide as the waistband, each next tier ``gather`` x as wide as the one above, its top gathered onto the
    tier above's lower edge. The tiers share the skirt's length equally."""
    top = cut.waist_y_m - WAISTBAND_HEIGHT_M
    step = (top - cut.hem_y_m) / cut.tiers
    width = cut.waist_girth_m
    tiers = []
    for t in range(cut.tiers):
        width *= cut.gather
        upper, lower = top - t * step, top - (t + 1) * step
        w = 0.25 * width
        last = t == cut.tiers - 1
        labels = ["hem" if last else "bottom", "side_l", "top", "side_r"]
        gather = {"ratio": float(cut.gather), "wave_m": GATHER_WAVE_M}
        tiers.append([
            panel(f"tier{t}_{side}", [(-w, lower), (w, lower), (w, upper), (-w, upper)], labels,
                  Placement("torso", {"arc": arc, "max_abs_x_m": 0.3, "gather": gather}))
            for side, arc in (("front", FRONT_ARC), ("back", BACK_ARC))
        ])
    extra: list[PatternStitch] = []
    for upper_tier, lower_tier in zip(tiers, tiers[1:]):
        for a, b in zip(upper_tier, lower_tier):
            # the upper tier's lower edge runs left to right, the lower tier's top right to left
            extra.append(stitch(a, "bottom", b, "top", gather=cut.gather))
        extra += side_seams(*lower_tier, ("side",))
    first = tiers[0]
    pattern = _banded(kind, list(first), cut, cut.gather, tuple(extra))
    return Pattern(kind, pattern.panels + tuple(p for tier in tiers[1:] for p in tier), pattern.stitches)


WRAP_OVERLAP = 0.5
"""A wrap skirt's front panels each reach this fraction of the front's width past the centre front (they overlap
over the middle half of the front)."""
WRAP_LAYER_M = 0.006
"""The over panel starts this far outside the under one."""


@dataclass(frozen=True)
class WrapCut:
    waist_y_m: float
    hip_y_m: float
    hem_y_m: float
    waist_girth_m: float
    hip_girth_m: float
    hem_girth_m: float


def wrap_skirt_pattern(cut: WrapCut, kind: str) -> Pattern:
    """A wrap skirt: a back panel and two front panels that overlap over the middle of the front, each with its
    own stretch of waistband. The fronts' free edges (``front``) run from the hem up the band to the waist: with
    the waist and the hem they make one opening, as on a real wrap skirt before it is tied."""
    from pipeline.pattern.library.skirt import SkirtCut, skirt_panel

    back = skirt_panel("skirt_back", SkirtCut(cut.waist_y_m, cut.hip_y_m, cut.hem_y_m, cut.waist_girth_m,
                                              cut.hip_girth_m, cut.hem_girth_m), BACK_ARC)
    band_back = band_panel("band_back", 0.5 * cut.waist_girth_m, cut.waist_y_m, BACK_ARC, "band")
    under, band_under = _wrap_front("skirt_under", "band_under", cut, over=False)
    over, band_over = _wrap_front("skirt_over", "band_over", cut, over=True)
    stitches = (
        # the over panel is the front's +U side (the body's left), the under panel its -U side (the right)
        stitch(over, "side_low_l", back, "side_low_r"), stitch(over, "side_high_l", back, "side_high_r"),
        stitch(back, "side_low_l", under, "side_low_r"), stitch(back, "side_high_l", under, "side_high_r"),
        stitch(band_over, "side_l", band_back, "side_r"), stitch(band_back, "side_l", band_under, "side_r"),
        stitch(band_back, "join_0", back, "top_0"), stitch(band_under, "join", under, "top"),
        stitch(band_over, "join", over, "top"),
    )
    return Pattern(kind, (band_back, band_under, band_over, back, under, over), stitches)


def _wrap_front(name: str, band_name: str, cut: WrapCut, over: bool) -> tuple[PatternPanel, PatternPanel]:
    """One front panel of a wrap skirt and its band, drafted as the under (right) panel, side seam at -U, and
    mirrored for the over panel. Shaped at the side seam as a plain skirt's front, straight at the free edge."""
    top = cut.waist_y_m - WAISTBAND_HEIGHT_M
    w_top, w_hip, w_hem = 0.25 * cut.waist_girth_m, max(0.25 * cut.hip_girth_m, 0.25 * cut.waist_girth_m), 0.25 * cut.hem_girth_m
    hip = min(cut.hip_y_m, top - 0.05)
    reach = WRAP_OVERLAP
    corners = [(-w_hem, cut.hem_y_m), (reach * w_hem, cut.hem_y_m), (reach * w_top, top), (-w_top, top), (-w_hip, hip)]
    labels = ["hem", "front", "top", "side_high_r", "side_low_r"]
    bow = (0.15 * (w_hip - w_top), 0.6 * (top - hip))
    controls = {3: ((-w_hip - bow[0], hip + bow[1]),)}
    band = [(-w_top, top), (reach * w_top, top), (reach * w_top, cut.waist_y_m), (-w_top, cut.waist_y_m)]
    band_labels = ["join", "front", "waist", "side_r"]
    # the under panel covers the front from the right side (angle pi) past the centre; the over one mirrors it
    share = 1.0 / (1.0 + reach)  # of each front's width, the part not doubled by the other front
    end = np.pi - (1.0 + reach) * np.pi / 2
    arc = (np.pi, end)
    if over:
        mirrored = [(-u, v) for u, v in reversed(corners)]
        corners = mirrored[3:] + mirrored[:3]  # from the free edge's hem corner, counter-clockwise
        labels = ["hem", "side_low_l", "side_high_l", "top", "front"]
        controls = {2: ((w_hip + bow[0], hip + bow[1]),)}
        band = [(-reach * w_top, top), (w_top, top), (w_top, cut.waist_y_m), (-reach * w_top, cut.waist_y_m)]
        band_labels = ["join", "side_l", "waist", "front"]
        arc = (np.pi - end, 0.0)
    params = {"arc": arc, "max_abs_x_m": 0.3, "girth_share": share, "layer_m": WRAP_LAYER_M if over else 0.0}
    skirt = panel(name, corners, labels, Placement("torso", params), controls)
    band_panel_ = panel(band_name, band, band_labels, Placement("torso", dict(params, ring="band")))
    return skirt, band_panel_
