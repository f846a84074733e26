"""Made to measure: a design cut into panels for a body (its tape measurements and landmarks)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from pipeline.parse.spec import GarmentSpec
from pipeline.pattern.design import FULL_SKIRTS, GarmentDesign
from pipeline.pattern.fit import arm_girth_m, shoulder_line
from pipeline.pattern.library.common import BACK_ARC, FRONT_ARC, split_straight_edge, stitch
from pipeline.pattern.library.garments import top_pattern
from pipeline.pattern.library.skirt import WAISTBAND_HEIGHT_M, SkirtCut, side_seams, skirt_panel, skirt_pattern
from pipeline.pattern.library.tops import BodiceCut, SleeveCut
from pipeline.pattern.library.pockets import CARGO_OUTSEAM_SHIFT_M
from pipeline.pattern.library.trousers import TrouserCut, trouser_pattern
from pipeline.pattern.model import Pattern
from pipeline.pattern.variation import SLEEVE_FRACTION, SeedVariation, leg_hem_y, skirt_hem_y, top_hem_y

NECK_DROP_M = {"crew": 0.075, "scoop": 0.13, "v": 0.17, "square": 0.11, "boat": 0.03}
NECK_HALF_WIDTH_M = {"crew": 0.075, "scoop": 0.09, "v": 0.08, "square": 0.085, "boat": 0.12}
ARMHOLE_DROP_M = 0.05
SLEEVE_EASE_M = 0.07
TANK_STRAP_M = 0.06
TURTLENECK_DROP_M = 0.02
"""A turtleneck's front neckline is cut this much lower than a crew's, so its 7 cm tube ends lower under the chin
(seeds 1 and 2, whose crew necklines were the shallowest, 6.6-7.1 cm, crossed the body; 7.6-8.6 cm ones
passed)."""


def measurements_used(body) -> dict[str, float]:
    m = body.measurements
    out = {k: round(float(getattr(m, k)), 4) for k in (
        "height_m", "neck_girth_m", "chest_girth_m", "waist_girth_m", "hip_girth_m", "shoulder_width_m",
        "arm_length_m", "inseam_m")}
    out.update({f"{k}_height_m": round(float(v), 4) for k, v in m.heights_m.items()})
    return out


def cut_pattern(design: GarmentDesign, spec: GarmentSpec, body, seed: int) -> Pattern:
    """The design's pattern, cut for ``body``."""
    rng = SeedVariation(seed, "cut|" + design.kind)
    if design.category == "skirt" and design.skirt in FULL_SKIRTS:
        pattern = _full_skirt(design, spec, body, rng)
    elif design.category == "skirt" and design.skirt == "wrap":
        from pipeline.pattern.library.wrap import wrap_skirt_pattern

        pattern = wrap_skirt_pattern(_skirt_cut(design, spec, body, rng), design.kind)
    elif design.category in ("skirt",):
        pattern = skirt_pattern(_skirt_cut(design, spec, body, rng), design.kind)
    elif design.category in ("trousers", "shorts"):
        cut = _trouser_cut(design, spec, body, rng)
        pattern = trouser_pattern(cut, design.kind)
        if design.pockets != "none":
            from pipeline.pattern.library.pockets import trouser_pockets

            panels, stitches = trouser_pockets(pattern.panels, pattern.stitches, design.pockets, cut.crotch_y_m)
            pattern = replace(pattern, panels=panels, stitches=stitches)
    elif design.category == "dress":
        pattern = _dress(design, spec, body, rng)
    elif design.category == "jumpsuit":
        pattern = _jumpsuit(design, spec, body, rng)
    else:
        from pipeline.pattern.library.dressed import components_of, dressed_top_pattern

        bodice, sleeve, parts = _bodice_cut(design, spec, body, rng, None), _sleeve_cut(design, body, rng), components_of(design)
        if parts.dressed():
            pattern = dressed_top_pattern(design.kind, bodice, sleeve, parts, body, rng)
        else:
            pattern = top_pattern(design.kind, bodice, sleeve, design.open_front)
        if design.pockets == "chest":
            from pipeline.pattern.library.pockets import chest_pocket

            panels, stitches = chest_pocket(pattern.panels, pattern.stitches, bodice.armpit_seam_y_m)
            pattern = replace(pattern, panels=panels, stitches=stitches)
        elif design.pockets == "pouch":
            from pipeline.pattern.library.pockets import pouch_front

            panels, stitches = pouch_front(pattern.panels, pattern.stitches, bodice.hem_y_m)
            pattern = replace(pattern, panels=panels, stitches=stitches)
    if design.belt:
        pattern = _belted(pattern, body, rng)
    return replace(pattern, design=design.to_dict(), measurements=measurements_used(body))


def _belted(pattern: Pattern, body, rng: SeedVariation) -> Pattern:
    """The garment with its belt at the body's natural waist (pipeline.pattern.library.belt)."""
    from pipeline.pattern.library.belt import BELT_WIDTH_M, belted

    width = rng.uniform("belt_width", *BELT_WIDTH_M)
    return belted(pattern, body, float(body.measurements.heights_m["waist"]), float(width))


def _bodice_cut(design: GarmentDesign, spec: GarmentSpec, body, rng: SeedVariation, hem_y_m: float | None) -> BodiceCut:
    m, h, lm = body.measurements, body.measurements.heights_m, body.landmarks
    # an off-shoulder bodice is cut by its own library (pipeline.pattern.library.offshoulder) from this cut's
    # chest, hem and underarm; its neck numbers are a crew's (unused)
    neckline = "crew" if design.neckline == "off_shoulder" else design.neckline
    neck_x = NECK_HALF_WIDTH_M[neckline] + rng.uniform("neck_width", -0.008, 0.008)
    shoulder_x = 0.5 * m.shoulder_width_m + (0.01 if design.open_front else 0.0)
    if design.sleeve == "none":
        shoulder_x = neck_x + TANK_STRAP_M + rng.uniform("strap", 0.0, 0.025)
    y_np, y_sp = shoulder_line(body, neck_x, shoulder_x)
    hem_y = hem_y_m if hem_y_m is not None else top_hem_y(spec, body, rng)
    if design.kind == "coat":
        hem_y = h["knee"] + 0.08
    chest_half = 0.25 * (m.chest_girth_m + design.ease_m)
    hem_girth = max(m.hip_girth_m if hem_y < h["hip"] + 0.06 else m.waist_girth_m, m.chest_girth_m * 0.9)
    return BodiceCut(
        hem_y_m=float(hem_y),
        armpit_seam_y_m=float(h["armpit"] - ARMHOLE_DROP_M - (0.02 if design.sleeve == "none" else 0.0)),
        shoulder_y_m=y_sp, neck_y_m=y_np,
        chest_half_m=float(chest_half),
        hem_half_m=float(max(0.25 * (hem_girth + design.ease_m), 0.9 * chest_half)),
        shoulder_x_m=float(shoulder_x), neck_x_m=float(neck_x),
        front_neck_drop_m=float(NECK_DROP_M[neckline] + rng.uniform("neck_drop", -0.01, 0.015)
                                + (TURTLENECK_DROP_M if design.collar == "turtleneck" else 0.0)),
        neckline=neckline,
        max_abs_x_m=float(lm["armpit_l"][0] + 0.01),
        **_shaped_waist(design, body),
    )


def _shaped_waist(design: GarmentDesign, body) -> dict[str, float]:
    """A tight top's side seams curve in to the waist and its ease (a fitted top without darts: on the reference
    body the waist is 15 cm under the chest, and a straight side seam from the hip to the chest stands that far
    off it); other fits hang straight."""
    if design.fit != "tight":
        return {}
    m = body.measurements
    return {"waist_y_m": float(m.heights_m["waist"]), "waist_half_m": float(0.25 * (m.waist_girth_m + design.ease_m))}


def _sleeve_cut(design: GarmentDesign, body, rng: SeedVariation) -> SleeveCut | None:
    if design.sleeve == "none":
        return None
    arm = body.measurements.arm_length_m
    end = arm * SLEEVE_FRACTION[design.sleeve] + rng.uniform("sleeve", -0.015, 0.015)
    fraction = min(end / arm, 0.95)
    ease = SLEEVE_EASE_M + 0.5 * design.ease_m
    cuff = arm_girth_m(body, "l", fraction) + (0.05 if design.sleeve == "long" else ease)
    return SleeveCut(length_m=float(max(end - 0.09, 0.04)), cap_height_m=0.09,
                     bicep_m=float(arm_girth_m(body, "l", 0.2) + ease), cuff_m=float(cuff))


def _skirt_cut(design: GarmentDesign, spec: GarmentSpec, body, rng: SeedVariation, waist_y_m: float | None = None) -> SkirtCut:
    m, h = body.measurements, body.measurements.heights_m
    waist_y = waist_y_m if waist_y_m is not None else h["waist"] + rng.uniform("waist", -0.04, 0.0)
    hip_girth = m.hip_girth_m + max(design.ease_m, 0.04)
    return SkirtCut(
        waist_y_m=float(waist_y), hip_y_m=float(h["hip"]), hem_y_m=float(skirt_hem_y(spec, body, rng)),
        waist_girth_m=float(m.waist_girth_m + 0.02), hip_girth_m=float(hip_girth),
        hem_girth_m=float(hip_girth * (1.0 + design.flare)), pleats=design.pleats,
        pleat_intake_m=float(rng.uniform("intake", 0.04, 0.07)) if design.pleats else 0.0,
        pleat_kind=design.pleat_kind,
    )


def _full_skirt(design: GarmentDesign, spec: GarmentSpec, body, rng: SeedVariation, waist_y_m: float | None = None,
                waist_girth_m: float | None = None) -> Pattern:
    """A circle, half-circle, gathered or tiered skirt with its waistband: a skirt's at the body's waist, a
    dress's band at its waist seam (``waist_y_m``) as wide as the bodice's sewn hem (``waist_girth_m``)."""
    from pipeline.pattern.library.skirts_full import FullSkirtCut, circle_skirt_pattern, gathered_skirt_pattern

    m, h = body.measurements, body.measurements.heights_m
    cut = FullSkirtCut(
        waist_y_m=float(waist_y_m if waist_y_m is not None else h["waist"] + rng.uniform("waist", -0.04, 0.0)),
        hem_y_m=float(skirt_hem_y(spec, body, rng)),
        waist_girth_m=float(waist_girth_m if waist_girth_m is not None else m.waist_girth_m + 0.02),
        sweep=0.5 if design.skirt == "half_circle" else 1.0, gather=design.gather, tiers=design.tiers)
    if design.skirt in ("circle", "half_circle"):
        return circle_skirt_pattern(cut, design.kind)
    if design.skirt == "gathered":
        return _gathered_skirt(design, cut, body, rng)
    return gathered_skirt_pattern(cut, design.kind)


GATHER_TUCK_M = 0.045
"""Fabric per tuck of a gathered skirt's top (a draft mesh's edge is 2-2.5 cm: a tuck needs two)."""


def _gathered_skirt(design: GarmentDesign, cut, body, rng: SeedVariation) -> Pattern:
    """A gathered skirt: a front and a back rectangle ``gather`` x the band's width, the extra taken up at the
    band by tucks of ``GATHER_TUCK_M`` (the pleated skirt's tucks, unpressed and at every few cm). The band
    then holds a seam of its own length: gathered as one long edge, the compressed top row pushed the band
    over the hips (the engine's cotton stretches 25% under that)."""
    half_band_m = 0.5 * cut.waist_girth_m
    intake_m = (design.gather - 1.0) * half_band_m
    tucks = max(2, int(intake_m / GATHER_TUCK_M))
    h = body.measurements.heights_m
    skirt = SkirtCut(waist_y_m=cut.waist_y_m, hip_y_m=float(h["hip"]), hem_y_m=cut.hem_y_m,
                     waist_girth_m=cut.waist_girth_m, hip_girth_m=cut.waist_girth_m,
                     hem_girth_m=cut.waist_girth_m, pleats=tucks, pleat_intake_m=intake_m / tucks, pleat_kind="knife")
    return skirt_pattern(skirt, design.kind)


LEG_HEM_EASE_M = 0.06
"""A leg's hem is at least the body's leg girth at the hem's height plus this (a shorts' hem at mid-thigh)."""


def _trouser_cut(design: GarmentDesign, spec: GarmentSpec, body, rng: SeedVariation) -> TrouserCut:
    m, h, lm = body.measurements, body.measurements.heights_m, body.landmarks
    thigh = _leg_girth_m(body, h["crotch"] - 0.05, 0.55) + 0.06 + 0.5 * design.ease_m
    hem_y = float(leg_hem_y(spec, body, rng))
    # the taper (hem over thigh) is a full-length leg's; a leg that ends on the thigh (shorts) is cut no tighter
    # than the thigh there: a 0.34 m hem on a 0.5 m mid-thigh pinched the cloth between the thighs, where it was
    # lifted through them
    hem_girth = max(thigh * (0.62 + design.flare), _leg_girth_m(body, hem_y, 0.0) + LEG_HEM_EASE_M, 0.3)
    return TrouserCut(
        waist_y_m=float(h["waist"] + rng.uniform("waist", -0.05, -0.01)), hip_y_m=float(h["hip"]),
        crotch_y_m=float(h["crotch"]), hem_y_m=hem_y,
        waist_girth_m=float(m.waist_girth_m + 0.03), hip_girth_m=float(m.hip_girth_m + design.ease_m),
        thigh_girth_m=float(thigh), hem_girth_m=float(hem_girth),
        hip_joint_y_m=float(lm["hip_l"][1]),
        outseam_shift_m=CARGO_OUTSEAM_SHIFT_M if design.pockets == "cargo" else 0.0,
        yoke=design.pockets == "jeans", scoop=design.pockets == "jeans",
    )


def _leg_girth_m(body, y_m: float, default_m: float) -> float:
    """Tape girth of the body's left leg at height ``y_m`` (``default_m`` where the section finds no leg)."""
    from pipeline.body.sections import section_components, tape_length_m

    pieces = [p for p in section_components(body.vertices, body.faces, float(y_m)) if p[:, 0].mean() > 0.02]
    return float(max(tape_length_m(p) for p in pieces)) if pieces else default_m


def _jumpsuit(design: GarmentDesign, spec: GarmentSpec, body, rng: SeedVariation) -> Pattern:
    """Trousers with equal front and back halves, and a bodice from the waistband up whose hem is as wide as
    each half of the band."""
    from pipeline.pattern.library.jumpsuit import jumpsuit_pattern

    leg_spec = replace(spec, category="trousers")
    cut = replace(_trouser_cut(design, leg_spec, body, rng), back_share=0.5)
    trousers = trouser_pattern(cut, design.kind)
    front_l = trousers.panel("front_l")
    top_half = front_l.edge_length_m([e.label for e in front_l.edges].index("top"))
    bodice = replace(_bodice_cut(design, spec, body, rng, cut.waist_y_m), hem_half_m=float(top_half))
    if design.sleeve == "none":
        # the straps carry the legs' weight too: wider than a tank top's (6-8.5 cm straps sheared below 20 deg at
        # the draft budget, 6 cm bib straps cut into the trapezius)
        neck_x = bodice.neck_x_m
        shoulder_x = neck_x + STRAP_M + (0.02 if design.straps == "bib" else 0.0)
        y_np, y_sp = shoulder_line(body, neck_x, shoulder_x)
        bodice = replace(bodice, neck_x_m=neck_x, shoulder_x_m=shoulder_x, neck_y_m=y_np, shoulder_y_m=y_sp,
                         front_neck_drop_m=bodice.front_neck_drop_m + (0.05 if design.straps == "bib" else 0.0))
    top = top_pattern(design.kind, bodice, _sleeve_cut(design, body, rng), False)
    if design.pockets != "none":
        from pipeline.pattern.library.pockets import trouser_pockets

        panels, stitches = trouser_pockets(trousers.panels, trousers.stitches, design.pockets, cut.crotch_y_m)
        trousers = replace(trousers, panels=panels, stitches=stitches)
    return jumpsuit_pattern(design.kind, top, trousers)


STRAP_M = 0.09
"""A sleeveless jumpsuit's strap width at the shoulder (the overalls' are 2 cm wider: denim legs are heavier)."""


def _dress(design: GarmentDesign, spec: GarmentSpec, body, rng: SeedVariation) -> Pattern:
    """A bodice to the waist seam (with the tops' components the design asks for, darted to the waist unless it
    is loose) and a skirt sewn to it."""
    h = body.measurements.heights_m
    waist_seam = float(h["waist"] + rng.uniform("waist", -0.02, 0.01))
    bodice = _bodice_cut(design, spec, body, rng, waist_seam)
    top, waist_half = _darted_to_the_waist(_dress_bodice(design, bodice, body, rng), design, bodice, body)
    if design.pleats:
        skirt_cut = replace(_skirt_cut(design, spec, body, rng, waist_seam), waist_girth_m=4.0 * waist_half)
        return _banded_dress(design, top, skirt_pattern(skirt_cut, design.kind))
    if design.skirt in FULL_SKIRTS:
        return _banded_dress(design, top, _full_skirt(design, spec, body, rng, waist_seam, 4.0 * waist_half))
    if design.skirt == "wrap":
        from pipeline.pattern.library.wrap import wrap_skirt_pattern

        skirt_cut = replace(_skirt_cut(design, spec, body, rng, waist_seam), waist_girth_m=4.0 * waist_half)
        return _banded_dress(design, top, wrap_skirt_pattern(skirt_cut, design.kind))
    # the skirt's top (below its would-be band) meets the bodice hem: the same half width at the same height
    skirt = replace(_skirt_cut(design, spec, body, rng, waist_seam + WAISTBAND_HEIGHT_M),
                    waist_girth_m=4.0 * waist_half)
    s_front, s_back = skirt_panel("skirt_front", skirt, FRONT_ARC), skirt_panel("skirt_back", skirt, BACK_ARC)
    s_front, front_seams = _under_hems(top, BODICE_FRONTS, s_front, "top_0")
    s_back, back_seams = _under_hems(top, ("back",), s_back, "top_0")
    stitches = top.stitches + side_seams(s_front, s_back, ("side_low", "side_high")) + front_seams + back_seams
    return Pattern(design.kind, _hems_sewn(top) + (s_front, s_back), stitches)


def _darted_to_the_waist(top: Pattern, design: GarmentDesign, bodice: BodiceCut, body) -> tuple[Pattern, float]:
    """The bodice with waist darts in its fronts and back (``pipeline.pattern.library.darts``) and the half width
    of one panel's sewn waist."""
    from pipeline.pattern.library.darts import darted_pattern, waist_darts

    m = body.measurements
    front, back, waist_half = waist_darts(bodice.chest_half_m, bodice.hem_half_m, m.waist_girth_m, design.fit,
                                          bodice.hem_y_m, m.heights_m["chest"])
    if not front:
        return top, bodice.hem_half_m
    darts = {name: front for name in BODICE_FRONTS if name != "placket"} | {"back": back}
    return darted_pattern(top, darts, "hem"), waist_half


def _dress_bodice(design: GarmentDesign, bodice: BodiceCut, body, rng: SeedVariation) -> Pattern:
    """The dress's bodice: the plain top, or the dressed one when the design asks for components."""
    from pipeline.pattern.library.dressed import components_of, dressed_top_pattern

    sleeve, parts = _sleeve_cut(design, body, rng), components_of(design)
    if parts.dressed():
        return dressed_top_pattern(design.kind, bodice, sleeve, parts, body, rng)
    return top_pattern(design.kind, bodice, sleeve, False)


BODICE_FRONTS = ("front", "front_l", "placket", "front_r")
"""Bodice panels whose hems make up the front waist seam (a buttoned bodice has three)."""


def _under_hems(top: Pattern, names: tuple[str, ...], skirt_panel, label: str, bodice_first: bool = True):
    """``skirt_panel`` with its straight top edge ``label`` cut where the hems of the bodice's pieces ``names`` meet
    (side by side across it; a darted hem is several pieces), and the stitches of each stretch to its piece (the
    bodice's edge as the stitch's first end unless ``bodice_first`` is False)."""
    from pipeline.pattern.library.darts import darted_edge_labels

    pieces = []
    for p in top.panels:
        if p.name in names:
            for hem in darted_edge_labels(p, "hem"):
                i = [x.label for x in p.edges].index(hem)
                pieces.append((float(p.corners_m[p.edges[i].start, 0]), p.edge_length_m(i), p, hem))
    # the skirt's top runs right to left (+U to -U): the pieces in that order, cut where each one's length ends
    pieces.sort(key=lambda x: -x[0])
    names_out = [f"{label}_{k}" for k in range(len(pieces))] if len(pieces) > 1 else [label]
    if len(pieces) > 1:
        e = skirt_panel.edges[[x.label for x in skirt_panel.edges].index(label)]
        u0, u1 = float(skirt_panel.corners_m[e.start, 0]), float(skirt_panel.corners_m[e.end, 0])
        ends = np.cumsum([length for _, length, _, _ in pieces])
        skirt_panel = split_straight_edge(skirt_panel, label, list(u0 + (u1 - u0) * ends[:-1] / ends[-1]), names_out)
    pairs = [((p, hem), (skirt_panel, name)) for (_, _, p, hem), name in zip(pieces, names_out)]
    return skirt_panel, tuple(stitch(*a, *b) if bodice_first else stitch(*b, *a) for a, b in pairs)


def _hems_sewn(top: Pattern) -> tuple:
    """The bodice's panels with their hems no longer an opening (sewn to the skirt)."""
    from pipeline.pattern.library.darts import darted_edge_labels

    sewn = BODICE_FRONTS + ("back",)
    return tuple(replace(p, edges=tuple(replace(e, label="") if e.label in darted_edge_labels(p, "hem") else e
                                        for e in p.edges))
                 if p.name in sewn else p for p in top.panels)


def _banded_dress(design: GarmentDesign, top: Pattern, skirt: Pattern) -> Pattern:
    """A bodice, a waistband under it and a skirt pattern hung from the band (a pleated skirt, its band's lower
    edge split where the pleats are tucked; a circle skirt's gores; a gathered or tiered skirt), the band's top
    edge sewn to the bodice hem."""
    band_front, band_back = skirt.panel("band_front"), skirt.panel("band_back")
    front, front_seams = _under_hems(top, BODICE_FRONTS, band_front, "waist", bodice_first=False)
    back, back_seams = _under_hems(top, ("back",), band_back, "waist", bodice_first=False)
    split = {"band_front": front, "band_back": back}
    panels = tuple(split.get(p.name, p) for p in skirt.panels)
    stitches = _reindexed(_reindexed(skirt.stitches, band_front, front), band_back, back)
    return Pattern(design.kind, top.panels + panels, top.stitches + stitches + front_seams + back_seams)


def _reindexed(stitches, old, new) -> tuple:
    """``stitches`` with their ends on ``old``'s edges moved to the same-labelled edges of ``new`` (``old`` with
    an edge split: the later edges' indices moved up)."""
    from pipeline.pattern.library.common import edge

    def moved(ref):
        return edge(new, old.edges[ref.edge].label) if ref.panel == old.name and not ref.line else ref

    return tuple(replace(s, a=moved(s.a), b=moved(s.b)) for s in stitches)
