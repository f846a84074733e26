"""What a pattern maker marks inside a panel besides its outline, worked out once in pattern metres for every
writer (the sheet's SVG / DXF / PDF and pattern.json's extras): where a pleat is folded and where the fold is laid,
and how long a buttonhole is cut.

Pleats (``pipeline.pattern.model.Fold``): the fabric between ``u_from_m`` and ``u_to_m`` is folded under and the
cloth to its right is carried left by the fold's width (``pipeline.pattern.place.folded_width``), so:
- a knife pleat is creased at ``u_to_m`` and that crease is laid onto ``u_from_m`` (the placement line);
- a box pleat is creased at both ``u_from_m`` and ``u_to_m``, the two creases meeting on the middle line.
The arrow of each crease points from its fold line to its placement line.
"""

from __future__ import annotations

from pipeline.pattern.model import Button, Fold

def pleat_lines_m(fold: Fold) -> tuple[tuple[float, ...], tuple[float, ...], tuple[tuple[float, float], ...]]:
    """(fold lines' U, placement lines' U, (from U, to U) of each crease's arrow) of one pleat, pattern metres."""
    if fold.kind == "box":
        mid = 0.5 * (fold.u_from_m + fold.u_to_m)
        return (fold.u_from_m, fold.u_to_m), (mid,), ((fold.u_from_m, mid), (fold.u_to_m, mid))
    return (fold.u_to_m,), (fold.u_from_m,), ((fold.u_to_m, fold.u_from_m),)


def buttonhole_length_m(button: Button) -> float:
    """The slit a button passes through: its diameter plus its thickness (the usual rule)."""
    return 2.0 * button.radius_m + button.thickness_m
