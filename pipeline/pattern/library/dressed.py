"""Tops with their components: the bodice and sleeves of pipeline.pattern.library.tops, with a front closure
(button placket, polo placket, zip, or open), a collar or a hood on the neckline or lapels with a fall collar
(pipeline.pattern.library.lapels), styled sleeves (puff, bell, raglan) and cuffs, or a strap neckline (spaghetti
straps, or a halter strap round the neck), or the off-shoulder neckline (pipeline.pattern.library.offshoulder). pipeline.pattern.library.garments.top_pattern
stays the plain top; this is the top the design dresses (a dress's bodice too).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from pipeline.pattern.library.closures import (
    DOUBLE_BREASTED_OVERLAP_M, PLACKET_WIDTH_M, POLO_PLACKET_M, placket_fronts, placket_stitches, zip_stitch,
)
from pipeline.pattern.library.collars import COLLARS, collar_panel, collar_stitches
from pipeline.pattern.library.common import relabel
from pipeline.pattern.library.garments import NECK
from pipeline.pattern.library.halter import halter_cut, halter_top_pattern
from pipeline.pattern.library.hoods import hood_cut, hood_panels, hood_stitches
from pipeline.pattern.library.lapels import fall_collar, lapel_cut, lapel_fronts, lapel_panels, lapel_stitches
from pipeline.pattern.library.offshoulder import off_shoulder_top_pattern, styled_off_shoulder_sleeve
from pipeline.pattern.library.raglan import raglan_bodice_panel, raglan_sleeves, raglan_stitches
from pipeline.pattern.library.sleeves import CUFF_HEIGHT_M, cuff_panel, cuff_stitches, styled_sleeve
from pipeline.pattern.library.straps import strap_cut, strap_top_pattern
from pipeline.pattern.library.tops import (
    BodiceCut, SleeveCut, bodice_panel, bodice_stitches, sleeve_panel, sleeve_stitches,
)
from pipeline.pattern.model import Pattern, PatternPanel


@dataclass(frozen=True)
class TopComponents:
    closure: str = "none"
    """``none`` (a pullover front), ``open``, ``buttons`` (full placket), ``half_placket`` (polo), ``zip``,
    ``double_breasted`` (a 10 cm overlap, two rows of buttons)."""
    buttons: int = 0
    collar: str = "none"
    """``none`` or a style of pipeline.pattern.library.collars.COLLARS."""
    hood: bool = False
    sleeve_style: str = "set_in"
    cuffs: bool = False
    straps: str = "none"
    """``none`` (the bodice's own shoulders), ``spaghetti`` (pipeline.pattern.library.straps) or ``halter``
    (pipeline.pattern.library.halter); both sleeveless, without closure, collar or hood."""
    lapels: str = "none"
    """``none`` or a style of pipeline.pattern.library.lapels.LAPEL_STYLES: the fronts turned back above the break
    point, with a fall collar (``collar`` is then ``none``); on an open, buttoned or double-breasted front."""
    off_shoulder: bool = False
    """The off-shoulder neckline (pipeline.pattern.library.offshoulder): sleeves in raglan seams under a casing
    round the chest and upper arms; a pullover front without collar or hood."""

    def dressed(self) -> bool:
        """Whether anything here differs from the plain top."""
        return self != TopComponents() and self != TopComponents(closure="open")


def components_of(design) -> TopComponents:
    """The components a GarmentDesign asks of a top."""
    closure = design.closure if design.closure != "none" else ("open" if design.open_front else "none")
    straps = design.straps if design.straps in ("spaghetti", "halter") else "none"
    return TopComponents(closure=closure, buttons=design.buttons, collar=design.collar, hood=design.hood,
                         sleeve_style=design.sleeve_style, cuffs=design.cuffs, straps=straps, lapels=design.lapels,
                         off_shoulder=design.neckline == "off_shoulder")


def _sleeves_with_cuffs(sleeve_l: PatternPanel, sleeve_r: PatternPanel, sleeve: SleeveCut, cuffs: bool,
                        stitches: list) -> list[PatternPanel]:
    """The sleeves, and their cuff bands (stitches appended) or their ends labelled as the arm openings."""
    if not cuffs:
        return [relabel(sleeve_l, {"cuff": "arm_l"}), relabel(sleeve_r, {"cuff": "arm_r"})]
    cuff_l, cuff_r = cuff_panel("cuff_l", sleeve, "arm_l"), cuff_panel("cuff_r", sleeve, "arm_r")
    stitches += cuff_stitches(sleeve_l, cuff_l) + cuff_stitches(sleeve_r, cuff_r)
    return [sleeve_l, sleeve_r, cuff_l, cuff_r]


def _length(p: PatternPanel, label: str) -> float:
    return p.edge_length_m([e.label for e in p.edges].index(label))


def dressed_top_pattern(kind: str, bodice: BodiceCut, sleeve: SleeveCut | None, parts: TopComponents, body, rng,
                        design: dict | None = None) -> Pattern:
    if parts.off_shoulder:
        if sleeve is None or parts.closure != "none" or parts.hood or parts.collar != "none":
            raise ValueError("off-shoulder: cut on a sleeved pullover front without collar or hood")
        sleeve, top_scale = styled_off_shoulder_sleeve(sleeve, parts.sleeve_style, parts.cuffs)
        return off_shoulder_top_pattern(kind, bodice, sleeve, body, parts.cuffs, top_scale, design)
    if parts.straps == "halter" and sleeve is None:
        return halter_top_pattern(kind, bodice, halter_cut(body, bodice, rng), design)
    if parts.straps != "none" and sleeve is None:
        return strap_top_pattern(kind, bodice, strap_cut(body, bodice, rng), design)
    # raglan sleeves come on a pullover front (the design says so in notes otherwise): the bodice is cut away
    # along the raglan seams and the sleeves' tops join the neckline
    raglan = parts.sleeve_style == "raglan" and sleeve is not None and parts.closure == "none" and not parts.hood
    cut_bodice = raglan_bodice_panel if raglan else bodice_panel
    back = cut_bodice("back", bodice, False)
    stitches = []
    placket = None
    lapel = None
    if parts.lapels != "none":
        if parts.closure not in ("open", "buttons", "double_breasted"):
            raise ValueError(f"lapels: cut on an open, buttoned or double-breasted front, not {parts.closure!r}")
        lapel = lapel_cut(body, bodice, parts.lapels, kind == "coat" or parts.closure == "double_breasted", rng)
        front_l, placket, front_r = lapel_fronts(bodice, lapel, parts.closure, parts.buttons)
        if placket is not None:
            stitches += placket_stitches(front_l, placket, front_r)
        fronts = (front_l, front_r)
    elif parts.closure in ("buttons", "half_placket", "double_breasted"):
        bottom = None
        if parts.closure == "half_placket":
            bottom = bodice.neck_y_m - bodice.front_neck_drop_m - POLO_PLACKET_M
        double = parts.closure == "double_breasted"
        front_l, placket, front_r = placket_fronts(
            bodice, DOUBLE_BREASTED_OVERLAP_M if double else PLACKET_WIDTH_M, bottom, parts.buttons, double)
        stitches += placket_stitches(front_l, placket, front_r)
        fronts: tuple = (front_l, front_r)
    elif parts.closure in ("open", "zip"):
        front_l = bodice_panel("front_l", bodice, True, "p")
        front_r = bodice_panel("front_r", bodice, True, "m")
        fronts = (front_l, front_r)
        if parts.closure == "zip":
            stitches.append(zip_stitch(front_l, front_r))
    else:
        front_l = front_r = cut_bodice("front", bodice, True)
        fronts = (front_l,)
    pair = (front_l, front_r) if len(fronts) == 2 else front_l
    panels: list[PatternPanel] = [front_l] + ([placket] if placket is not None else []) + list(fronts[1:]) + [back]

    # the neckline from a centre-front point round to it, in the direction each panel's outline runs it
    neck_loop = [(front_r, "neck_m"), (back, "neck_p"), (back, "neck_m"), (front_l, "neck_p")]
    if raglan:
        if parts.cuffs:
            sleeve = replace(sleeve, length_m=max(sleeve.length_m - CUFF_HEIGHT_M, 0.04))
        raglan_l, raglan_r = raglan_sleeves(sleeve, bodice, front_l, back)
        stitches += raglan_stitches(front_l, back, raglan_l, raglan_r)
        neck_loop = [(front_r, "neck_m"), (raglan_r, "neck"), (back, "neck_p"), (back, "neck_m"),
                     (raglan_l, "neck"), (front_l, "neck_p")]
    else:
        stitches += bodice_stitches(pair, back)
    if placket is not None and lapel is None:
        neck_loop.insert(0, (placket, "neck"))
    if lapel is not None:
        lapels = lapel_panels(front_l, front_r, lapel)
        collar = fall_collar(lapel, neck_loop)
        stitches += lapel_stitches(front_l, front_r, lapels, collar, neck_loop)
        panels += [*lapels, collar]
    elif parts.hood:
        neck_p = front_l.edges[[e.label for e in front_l.edges].index("neck_p")]
        cut = hood_cut(body, _length(front_l, "neck_p"), _length(back, "neck_m"),
                       float(front_l.corners_m[neck_p.end, 1]), rng)
        hood_l, hood_r = hood_panels(cut)
        stitches += hood_stitches(hood_l, hood_r, (front_l, "neck_p"), (front_r, "neck_m"), back)
        panels += [hood_l, hood_r]
    elif parts.collar != "none":
        if COLLARS[parts.collar].closed:
            # a tube's seam goes at the centre back: the loop starts there (the back's -U neck edge leaves it)
            start = next(i for i, (p, label) in enumerate(neck_loop) if p is back and label == "neck_m")
            neck_loop = neck_loop[start:] + neck_loop[:start]
        collar = collar_panel(parts.collar, [_length(p, label) for p, label in reversed(neck_loop)])
        stitches += collar_stitches(collar, neck_loop)
        panels.append(collar)

    arm: dict[str, dict[str, str]] = {}
    if raglan:
        panels += _sleeves_with_cuffs(raglan_l, raglan_r, sleeve, parts.cuffs, stitches)
    elif sleeve is not None:
        if parts.cuffs:
            sleeve = SleeveCut(max(sleeve.length_m - CUFF_HEIGHT_M, 0.04), sleeve.cap_height_m, sleeve.bicep_m,
                               sleeve.cuff_m)
        sleeve = styled_sleeve(sleeve, _length(back, "armhole_p"), parts.sleeve_style)
        sleeve_l, sleeve_r = sleeve_panel("sleeve_l", sleeve, "arm_l"), sleeve_panel("sleeve_r", sleeve, "arm_r")
        stitches += sleeve_stitches(pair, back, sleeve_l, sleeve_r)
        panels += _sleeves_with_cuffs(sleeve_l, sleeve_r, sleeve, parts.cuffs, stitches)
    else:
        arm = {"front": {"armhole_p": "arm_l", "armhole_m": "arm_r"},
               "back": {"armhole_m": "arm_l", "armhole_p": "arm_r"}}
    out = []
    for p in panels:
        mapping = dict(NECK)
        if arm and p.name in ("front", "front_l", "front_r", "back"):
            mapping.update(arm["back" if p.name == "back" else "front"])
        out.append(relabel(p, mapping))
    return Pattern(kind, tuple(out), tuple(stitches), dict(design or {}))
