"""A wrap skirt: a back panel and two front panels that cross over the centre front, held by a closed waistband.

The overlap (the outer front) runs from the body's left side seam past the centre front; the underlap (the inner
one) from the right side seam past the centre the other way. A real wrap ties both into its band; a 2-manifold
seam joins two sheets, so here the overlap and the underlap's uncovered part are sewn to the band, and the
underlap's top under the overlap is sewn onto the overlap's inside along a line ``UNDERLAP_LINE_DROP_M`` below the
band (a ``SewnOnSite``, as a pocket's flap). The band is sewn closed at both sides, so the skirt hangs from the
waist as a closed skirt does (last session's split band, open at the front, slid off the hips). The wrap's
opening is the overlap's front edge (and the underlap's, behind it): one boundary loop with the hem.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from pipeline.pattern.library.common import BACK_ARC, FRONT_ARC, panel, stitch
from pipeline.pattern.library.skirt import (
    WAISTBAND_HEIGHT_M, CurvedHem, SkirtCut, StraightHem, band_panel, level_hem, side_seams, skirt_panel,
)
from pipeline.pattern.model import EdgeRef, Pattern, PatternPanel, PatternStitch, Placement, SewnOnSite

OVERLAP_FRACTION = 0.6
"""How far each front crosses past the centre front, as a fraction of the front's half-width (at every row)."""
UNDERLAP_LINE_DROP_M = 0.04
"""The underlap's top is sewn onto the overlap's inside this far below the band seam (clear of it by more than
a draft mesh's edge, as a cargo flap's line is)."""
FREE_CORNER_M = 0.03
"""The overlap's top runs this far past the band's split point unsewn, so the underlap's line starts inside the
overlap's outline (a stitch line may not touch its host's edge)."""
OVERLAP_STANDOFF_M = 0.008
"""The overlap is laid this far outside the underlap (two of the cloth's contact thicknesses)."""


def _half_widths(cut: SkirtCut) -> tuple[float, float, float, CurvedHem | StraightHem]:
    """(top, hip) half-widths of the front (a plain skirt front's), the height of its hip corner, and its hem."""
    plain = skirt_panel("front", replace(cut, pleats=0, pleat_intake_m=0.0), FRONT_ARC)
    c = plain.corners_m
    w_hip, hip = float(c[2, 0]), float(c[2, 1])
    return float(c[3, 0]), w_hip, hip, level_hem(w_hip, hip, 0.25 * cut.hem_girth_m, cut.hem_y_m)


def _front_placement(standoff_m: float, hem: CurvedHem | StraightHem) -> Placement:
    # both fronts lay U on the whole front arc by the front's own half-width at the row (``span: mirrored``), so a
    # point of the underlap and the overlap with the same U starts at the same angle, and each counts half the
    # front's width towards the ring's girth
    params = {"arc": FRONT_ARC, "max_abs_x_m": 0.3, "span": "mirrored", "standoff_m": standoff_m}
    if isinstance(hem, CurvedHem):
        params["bottom_v_m"] = hem.point(1.0)[1]  # as the plain front's: the curve's middle laid as its corners' row
    return Placement("torso", params)


def _curved(edge: int, controls: tuple[tuple[float, float], ...]) -> dict[int, tuple[tuple[float, float], ...]]:
    return {edge: controls} if controls else {}


def wrap_fronts(cut: SkirtCut) -> tuple[PatternPanel, PatternPanel, tuple[PatternStitch, ...]]:
    """The overlap (with the underlap's line as a site on its inside), the underlap, and the stitch between them."""
    w_top, w_hip, hip, hem = _half_widths(cut)
    top = cut.waist_y_m - WAISTBAND_HEIGHT_M
    a_top = OVERLAP_FRACTION * w_top
    split = -a_top + FREE_CORNER_M
    line_v = top - UNDERLAP_LINE_DROP_M
    bow = (0.15 * (w_hip - w_top), 0.6 * (top - hip))
    # each front's hem is the plain front's (level) hem from its side seam to OVERLAP_FRACTION past the centre
    overlap = panel("skirt_overlap", [
        hem.point(-OVERLAP_FRACTION), hem.point(1.0), (w_hip, hip), (w_top, top), (split, top), (-a_top, top),
    ], ["hem", "side_low_l", "side_high_l", "top", "hem", "hem"], _front_placement(OVERLAP_STANDOFF_M, hem),
        {2: ((w_hip + bow[0], hip + bow[1]),), **_curved(0, hem.controls(-OVERLAP_FRACTION, 1.0))})
    underlap = panel("skirt_underlap", [
        hem.point(-1.0), hem.point(OVERLAP_FRACTION), (a_top, line_v), (split, line_v), (split, top), (-w_top, top),
        (-w_hip, hip),
    ], ["hem", "hem", "under_line", "hem", "top", "side_high_r", "side_low_r"], _front_placement(0.0, hem),
        {5: ((-w_hip - bow[0], hip + bow[1]),), **_curved(0, hem.controls(-1.0, OVERLAP_FRACTION))})
    chain = np.array([(a_top, line_v), (split, line_v)])
    # the overlap's faces below the line are cut loose from it (a slit): the underlap is sewn to the line's vertices
    # the faces above keep, and the overlap's lower part hangs from the slit's ends and its uncut sides, outside the
    # underlap. The region runs counter-clockwise, flaring out below the line's ends so every face under it is in.
    region = np.array([(split, line_v), (split - 0.5, cut.hem_y_m - 0.1), (a_top + 0.5, cut.hem_y_m - 0.1),
                       (a_top, line_v)])
    site = SewnOnSite("underlap", chain, region)
    overlap = replace(overlap, sites=(site,))
    seam = PatternStitch(EdgeRef(underlap.name, 2), EdgeRef(overlap.name, -1, site.line_name(0)), reverse=False)
    return overlap, underlap, (seam,)


def wrap_skirt_pattern(cut: SkirtCut, kind: str = "wrap skirt") -> Pattern:
    """Back, overlap and underlap, and a two-piece band sewn closed; the band's front half is split where the
    overlap's sewn top ends (the overlap on its left stretch, the underlap on its right)."""
    cut = replace(cut, pleats=0, pleat_intake_m=0.0)
    back = skirt_panel("skirt_back", cut, BACK_ARC)
    overlap, underlap, seam = wrap_fronts(cut)
    split_u = float(overlap.corners_m[4, 0])
    band_front = band_panel("band_front", 0.5 * cut.waist_girth_m, cut.waist_y_m, FRONT_ARC, "band", [split_u])
    band_back = band_panel("band_back", 0.5 * cut.waist_girth_m, cut.waist_y_m, BACK_ARC, "band", [])
    stitches = (
        stitch(overlap, "side_low_l", back, "side_low_r"), stitch(overlap, "side_high_l", back, "side_high_r"),
        stitch(back, "side_low_l", underlap, "side_low_r"), stitch(back, "side_high_l", underlap, "side_high_r"),
        *side_seams(band_front, band_back, ("side",)),
        # the band's lower edge: join_0 its right (+U) stretch, join_1 its left
        stitch(band_front, "join_0", overlap, "top"), stitch(band_front, "join_1", underlap, "top"),
        stitch(band_back, "join_0", back, "top_0"),
        *seam,
    )
    return Pattern(kind, (band_front, band_back, back, overlap, underlap), stitches)
