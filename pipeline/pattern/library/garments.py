"""Garment assemblies: panels from the library cut to a body's measurements, with their stitches."""

from __future__ import annotations

from dataclasses import replace

from pipeline.pattern.library.common import relabel, stitch
from pipeline.pattern.library.tops import (
    BodiceCut, SleeveCut, bodice_panel, bodice_stitches, fitted_sleeve, sleeve_panel, sleeve_stitches,
)
from pipeline.pattern.model import Pattern

NECK = {"neck_p": "neck", "neck_m": "neck"}


def top_pattern(kind: str, bodice: BodiceCut, sleeve: SleeveCut | None, open_front: bool = False,
                design: dict | None = None) -> Pattern:
    """A top: bodice, optional set-in sleeves, optionally open at the centre front."""
    if open_front:
        front_p = bodice_panel("front_l", bodice, True, "p")
        front_m = bodice_panel("front_r", bodice, True, "m")
        fronts = (front_p, front_m)
    else:
        front_p = front_m = bodice_panel("front", bodice, True)
        fronts = front_p
    back = bodice_panel("back", bodice, False)
    stitches = list(bodice_stitches(fronts, back))
    panels = list((front_p, front_m) if open_front else (front_p,)) + [back]
    if sleeve is not None:
        sleeve = fitted_sleeve(sleeve, back.edge_length_m(_edge_index(back, "armhole_p")))
        sleeve_l, sleeve_r = sleeve_panel("sleeve_l", sleeve, "arm_l"), sleeve_panel("sleeve_r", sleeve, "arm_r")
        stitches += sleeve_stitches(fronts, back, sleeve_l, sleeve_r)
        panels += [relabel(sleeve_l, {"cuff": "arm_l"}), relabel(sleeve_r, {"cuff": "arm_r"})]
        arm = {}
    else:
        arm = {"front": {"armhole_p": "arm_l", "armhole_m": "arm_r"}, "back": {"armhole_m": "arm_l", "armhole_p": "arm_r"}}
    out = []
    for p in panels:
        mapping = dict(NECK)
        mapping.update(arm.get("back" if p.name == "back" else "front", {}) if arm else {})
        out.append(relabel(p, mapping))
    return Pattern(kind, tuple(out), tuple(stitches), dict(design or {}))


def _edge_index(p, label: str) -> int:
    return [e.label for e in p.edges].index(label)
