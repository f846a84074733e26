"""Full skirts: circle and half-circle skirts cut as gores, and tiered skirts (each tier wider than the one above,
gathered onto it). (A gathered skirt is a rectangle tucked at its band: ``pipeline.pattern.cut``.) Pattern V is world height, as for every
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
    """A tiered skirt: each tier a front and a back rectangle, the first ``gather`` x as wide as the waistband,
    each next tier ``gather`` x as wide as the one above, its top gathered onto the tier above's lower edge (one
    long edge each: the cloth takes the extra length up). The tiers share the skirt's length equally."""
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

