"""Jumpsuits and overalls: a bodice (with sleeves, or sleeveless on straps) sewn at the waist to trousers'
waistband, whose top edge is then a seam instead of the waist opening."""

from __future__ import annotations

from pipeline.pattern.library.common import stitch
from pipeline.pattern.model import Pattern


def jumpsuit_pattern(kind: str, top: Pattern, trousers: Pattern, design: dict | None = None) -> Pattern:
    """``top``'s front and back hems sewn to the top of ``trousers``' waistband halves (cut to the same
    widths: the trousers' front and back halves equal, the bodice's hem as wide as each half)."""
    front, back = top.panel("front"), top.panel("back")
    band_front, band_back = trousers.panel("band_front"), trousers.panel("band_back")
    waist_seams = (stitch(band_front, "waist", front, "hem"), stitch(band_back, "waist", back, "hem"))
    return Pattern(kind, top.panels + trousers.panels, top.stitches + trousers.stitches + waist_seams,
                   dict(design or {}))
