"""Sleeve styles on the set-in sleeve (pipeline.pattern.library.tops): puff (the cap cut longer than the armhole,
gathered as it is sewn: both edges get the same stitch count, so the cap's extra length bunches into the
armhole), bell (the hem flared out), and a cuff band sewn to a long sleeve's end.
"""

from __future__ import annotations

from dataclasses import replace

from pipeline.pattern.library.common import panel, stitch
from pipeline.pattern.library.tops import CAP_EASE, SleeveCut, fitted_sleeve
from pipeline.pattern.model import PatternPanel, PatternStitch, Placement

SLEEVE_STYLES = ("set_in", "puff", "bell", "raglan")
"""``raglan``: pipeline.pattern.library.raglan (its own bodice cut, not a set-in sleeve)."""
PUFF_GATHER = 1.35
"""A puff sleeve's cap over the armhole it is gathered into (a set-in cap is eased in at CAP_EASE)."""
PUFF_BICEP = 1.3
"""A puff sleeve is this much wider at the underarm than a set-in one (the fullness the gathers hold)."""
BELL_FLARE = 1.9
"""A bell sleeve's hem over its width at the underarm."""
CUFF_HEIGHT_M = 0.055


def styled_sleeve(cut: SleeveCut, armhole_m: float, style: str) -> SleeveCut:
    """The sleeve cut for ``style``, its cap fitted to an armhole edge of ``armhole_m``."""
    if style == "puff":
        wide = replace(cut, bicep_m=cut.bicep_m * PUFF_BICEP)
        # fitted_sleeve makes each cap half CAP_EASE x the edge it is given: give it the gathered length
        return fitted_sleeve(wide, armhole_m * PUFF_GATHER / CAP_EASE)
    fitted = fitted_sleeve(cut, armhole_m)
    if style == "bell":
        return replace(fitted, cuff_m=max(fitted.cuff_m, fitted.bicep_m) * BELL_FLARE)
    return fitted


def cuff_panel(name: str, sleeve: SleeveCut, limb: str) -> PatternPanel:
    """A band as wide round as the sleeve's end, its upper edge (``join``) sewn to the sleeve's end, its ends
    sewn to each other, its lower edge the arm opening ``limb``."""
    w, h = 0.5 * sleeve.cuff_m, CUFF_HEIGHT_M
    corners = [(-w, -h), (w, -h), (w, 0.0), (-w, 0.0)]
    return panel(name, corners, [limb, "side_p", "join", "side_m"],
                 Placement("cuff", {"base_v_m": 0.0, "limb": limb}))


def cuff_stitches(sleeve: PatternPanel, cuff: PatternPanel) -> tuple[PatternStitch, ...]:
    return (stitch(sleeve, "cuff", cuff, "join"), stitch(cuff, "side_p", cuff, "side_m"))
