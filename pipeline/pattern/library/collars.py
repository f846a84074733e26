"""Collars sewn to the neckline: one strip whose lower edge is split into ``join_<k>`` stretches, one per neckline
edge it is sewn to, so each stretch pairs with an edge of its own length. The style sets its height, its ends
(pointed, square, rounded) and how it is laid: standing up the neck or lying out over the shoulders. Its top and
ends are the garment's ``neck`` opening.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from pipeline.pattern.library.common import panel, stitch
from pipeline.pattern.model import PatternPanel, PatternStitch, Placement


@dataclass(frozen=True)
class CollarStyle:
    height_m: float
    """Strip height (stand and fall together for a one-piece shirt or polo collar)."""
    end_reach_m: float
    """How far each top corner reaches past the lower edge's end: > 0 a point (shirt), < 0 cut back (mandarin)."""
    top_scale: float
    """Top edge length over the neckline's: > 1 lets the collar spread out (a peter pan lies flat on the
    shoulders), < 1 hugs the neck."""
    rise: float
    spread: float
    """How it is laid: the direction off the neckline is ``rise`` x up + ``spread`` x away from the neck."""
    front_spread: float = 0.0
    """Extra spread where the neckline faces forward (a collar leans out under the chin)."""
    rounded: bool = False
    flat_turn: float = 0.0
    """> 0: a flat collar, drafted as a ring sector (its seam an arc turning this fraction of a full turn) so it
    lies out over the shoulders instead of standing up as a straight strip would; ``top_scale`` is then unused."""
    closed: bool = False
    """The strip's two ends are sewn to each other (``end_p`` to ``end_m``): a tube round the neck whose only
    opening is its top edge (a turtleneck, on a pullover's neckline that starts and ends at the centre back)."""


COLLARS: dict[str, CollarStyle] = {
    "shirt": CollarStyle(0.075, 0.03, 1.12, rise=1.0, spread=0.45, front_spread=0.9),
    "polo": CollarStyle(0.065, 0.0, 1.1, rise=1.0, spread=0.4, front_spread=0.9),
    "mandarin": CollarStyle(0.035, -0.012, 0.96, rise=1.0, spread=-0.05, front_spread=0.4, rounded=True),
    # laid almost flat out from the neckline (just above the bodice), it settles onto the shoulders
    "peter_pan": CollarStyle(0.065, 0.0, 1.0, rise=0.25, spread=1.0, flat_turn=0.85),
    # one layer standing round the neck, twice the mandarin's height; a folded (two-layer) tube would rest its
    # outer layer a contact thickness off the inner one all round, where the lift off the body and the relax can
    # push one through the other. Its top is as long as the neckline: drawn in to 0.9x, the two tightest necklines'
    # tubes (tops of 0.33-0.34 m round a 0.34 m neck) crossed the body
    "turtleneck": CollarStyle(0.07, 0.0, 1.0, rise=1.0, spread=-0.05, front_spread=0.3, closed=True),
}
"""Collar styles by the word that asks for them (design.collar)."""


def collar_panel(style_name: str, segment_lengths_m: Sequence[float]) -> PatternPanel:
    """A collar for a neckline made of edges of ``segment_lengths_m`` (in the order the collar's lower edge runs,
    left to right): lower edge on V = 0 from U = 0 to the neckline's length."""
    style = COLLARS[style_name]
    if style.flat_turn > 0.0:
        return _flat_collar(style, segment_lengths_m)
    total = float(sum(segment_lengths_m))
    stops = [0.0]
    for length in segment_lengths_m:
        stops.append(stops[-1] + float(length))
    grow = 0.5 * (style.top_scale - 1.0) * total
    h, reach = style.height_m, style.end_reach_m + grow
    corners = [(u, 0.0) for u in stops] + [(total + reach, h), (-reach, h)]
    n = len(segment_lengths_m)
    labels = [f"join_{k}" for k in range(n)] + (["end_p", "neck", "end_m"] if style.closed else ["neck"] * 3)
    controls = {}
    if style.rounded:
        # round the front ends: each end edge bows out towards the top's corner
        controls[n] = ((total + reach + 0.35 * h, 0.45 * h),)
        controls[n + 2] = ((-reach - 0.35 * h, 0.45 * h),)
    placement = Placement("collar", {"base_v_m": 0.0, "rise": style.rise, "spread": style.spread,
                                     "front_spread": style.front_spread})
    return panel("collar", corners, labels, placement, controls)


def collar_stitches(collar: PatternPanel, neck_loop: Sequence[tuple[PatternPanel, str]]) -> tuple[PatternStitch, ...]:
    """``neck_loop``: the neckline edges as (panel, label), in the direction their panels run them (each panel's
    outline counter-clockwise) from a centre-front point round to it. The collar's lower edge, laid face to face,
    runs the other way: its stretch k meets the loop's edge n - 1 - k."""
    n = len(neck_loop)
    joins = tuple(stitch(collar, f"join_{k}", *neck_loop[n - 1 - k]) for k in range(n))
    if any(e.label == "end_p" for e in collar.edges):
        # a closed tube: its right end (bottom to top) meets its left end (top to bottom) face to face
        joins += (stitch(collar, "end_p", collar, "end_m"),)
    return joins


OUTER_ARC_PIECES = 6


def arc_edge(r: float, a: float, b: float) -> tuple[tuple[float, float], tuple[float, float]]:
    """Cubic controls of the circle arc of radius ``r`` round the origin from angle ``a`` to ``b``."""
    h = 4.0 / 3.0 * np.tan(abs(b - a) / 4.0) * r * np.sign(b - a)
    p = lambda t: np.array([r * np.cos(t), r * np.sin(t)])
    tangent = lambda t: np.array([-np.sin(t), np.cos(t)])
    return tuple(p(a) + h * tangent(a)), tuple(p(b) - h * tangent(b))


def _flat_collar(style: CollarStyle, segment_lengths_m: Sequence[float]) -> PatternPanel:
    """A ring sector round the pattern origin: the seam (``join_<k>`` arcs, left to right) on the inner circle
    turning clockwise over its top, the outer edge (the opening) back round the outer circle, straight ends."""
    total = float(sum(segment_lengths_m))
    turn = 2.0 * np.pi * style.flat_turn
    r_in = total / turn
    r_out = r_in + style.height_m
    angles = [np.pi / 2 + turn / 2]
    for length in segment_lengths_m:
        angles.append(angles[-1] - float(length) / r_in)
    corners = [(r_in * np.cos(a), r_in * np.sin(a)) for a in angles]
    outer = np.linspace(angles[-1], angles[0], OUTER_ARC_PIECES + 1)
    corners += [(r_out * np.cos(a), r_out * np.sin(a)) for a in outer]
    n = len(segment_lengths_m)
    labels = [f"join_{k}" for k in range(n)] + ["neck"] * (OUTER_ARC_PIECES + 2)
    controls = {k: arc_edge(r_in, angles[k], angles[k + 1]) for k in range(n)}
    controls.update({n + 1 + k: arc_edge(r_out, outer[k], outer[k + 1]) for k in range(OUTER_ARC_PIECES)})
    placement = Placement("collar", {"base_v_m": 0.0, "rise": style.rise, "spread": style.spread,
                                     "front_spread": style.front_spread,
                                     "polar": (float(r_in), float(angles[0]), float(angles[-1]))})
    return panel("collar", corners, labels, placement, controls)
