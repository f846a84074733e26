"""Waist darts: the wedges a fitted bodice's pattern takes out of its waist edge, sewn shut so the flat panel
becomes a cone over the bust (front) or the shoulder blades (back) and meets the waist it is sewn to.

A bodice cut as a box hangs from the bust like an apron: on the reference body a dress's straight bodice is 0.85 m
round its waist seam against a 0.69 m waist (16 cm of ease; a fitted dress has 2.5-4). Side seams alone cannot take
that in without narrowing the chest, so pattern makers put it in darts under the bust points and the shoulder
blades. Here a dart is a notch in the straight waist edge (two legs meeting at its point), its legs stitched to each
other; the weld drops the triangles the closed notch folds to nothing, as for a tuck.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from pipeline.pattern.library.common import edge, stitch, with_edge_replaced
from pipeline.pattern.mesh import vertical_hits
from pipeline.pattern.model import EdgeRef, Pattern, PatternPanel, PatternStitch

WAIST_EASE_M = {"tight": 0.025, "regular": 0.04}
"""Girth a darted bodice keeps over the body's waist at its waist seam, by fit (pattern makers give a fitted
bodice 2.5-4 cm); a loose bodice is cut without darts and hangs."""
FRONT_DART_U_M = 0.075
"""Centre front to a front dart's centre: under the bust point (the reference body's is 6.5 cm from the centre,
its under-bust hollow widest 8-9 cm out)."""
BACK_DART_U_M = 0.085
FRONT_DART_TOP_BELOW_CHEST_M = 0.03
"""A front dart ends this far below the chest line (a dart run to the bust point itself makes a peak there)."""
BACK_DART_LENGTH_M = 0.14
MIN_DART_WIDTH_M = 0.008
"""Narrower than this a dart is left out (the side seams take it)."""
DART_POINT_CLEARANCE_M = 0.04
"""A dart's point stays this far below the panel's outline above it (a halter's low back)..."""
MIN_DART_LENGTH_M = 0.06
"""... and a dart that would be shorter than this is left out."""


@dataclass(frozen=True)
class Dart:
    """A wedge cut into a panel's straight edge: its mouth centred at pattern U ``u_m`` and ``width_m`` wide, its
    point at pattern V ``point_v_m``."""

    u_m: float
    width_m: float
    point_v_m: float


def darted_edge_labels(p: PatternPanel, label: str) -> list[str]:
    """The labels of the pieces ``label`` was cut into by ``with_darts`` (in the edge's direction), or ``[label]``
    when the panel has none."""
    pieces = [e.label for e in p.edges if e.label.startswith(label + "_") and e.label[len(label) + 1:].isdigit()]
    return pieces or [label]


def with_darts(p: PatternPanel, label: str, darts: Sequence[Dart]) -> tuple[PatternPanel, tuple[PatternStitch, ...]]:
    """``p`` with ``darts`` cut into its straight edge ``label`` and the stitches that close them. The edge's pieces
    are named ``label_0``, ``label_1``... in its direction, each dart's legs ``dart_k_in`` (mouth to point) and
    ``dart_k_out``. A dart too narrow to sew, or whose mouth would leave less than its own width of the edge at
    either end, is left out."""
    ref = edge(p, label)
    e = p.edges[ref.edge]
    a, b = p.corners_m[e.start], p.corners_m[e.end]
    if e.control_m or abs(b[0] - a[0]) < 1e-9:
        raise ValueError(f"panel {p.name}: edge {label!r} is curved or runs along V; darts are cut across U")
    length = float(np.linalg.norm(b - a))
    along = (b - a) / length
    outline = p.outline()
    placed = sorted((((d.u_m - a[0]) / (b[0] - a[0]) * length, _below_outline(d, outline, float(a[1])))
                     for d in darts), key=lambda x: x[0])
    kept = [(t, d) for t, d in placed if d.width_m >= MIN_DART_WIDTH_M and abs(d.point_v_m - a[1]) >= MIN_DART_LENGTH_M
            and 1.5 * d.width_m < t < length - 1.5 * d.width_m]
    if not kept:
        return p, ()
    between, labels = [], [f"{label}_0"]
    for n, (t, d) in enumerate(kept):
        point = a + t * along
        between += [a + (t - 0.5 * d.width_m) * along, (point[0], d.point_v_m), a + (t + 0.5 * d.width_m) * along]
        labels += [f"dart_{n}_in", f"dart_{n}_out", f"{label}_{n + 1}"]
    out = with_edge_replaced(p, ref.edge, between, labels)
    # the leg from the point back down meets the leg up to it mouth to mouth, point to point
    return out, tuple(stitch(out, f"dart_{n}_in", out, f"dart_{n}_out") for n in range(len(kept)))


def _below_outline(d: Dart, outline: np.ndarray, edge_v_m: float) -> Dart:
    """``d`` with its point no higher than ``DART_POINT_CLEARANCE_M`` under the outline above its mouth."""
    above = [v for v in vertical_hits(outline, d.u_m) if v > edge_v_m + 1e-6]
    if not above:
        return d
    return replace(d, point_v_m=min(d.point_v_m, min(above) - DART_POINT_CLEARANCE_M))


def shifted_edge_refs(stitches: Sequence[PatternStitch], panel_name: str, index: int,
                      added: int) -> tuple[PatternStitch, ...]:
    """``stitches`` with their ends on ``panel_name``'s outline edges after ``index`` moved ``added`` places on
    (the edge ``index`` replaced by ``added + 1`` edges); a stitch on the replaced edge itself is an error."""

    def moved(ref: EdgeRef) -> EdgeRef:
        if ref.panel != panel_name or ref.line:
            return ref
        if ref.edge == index:
            raise ValueError(f"panel {panel_name}: edge {index} is sewn; it cannot take darts")
        return replace(ref, edge=ref.edge + added) if ref.edge > index else ref

    return tuple(replace(s, a=moved(s.a), b=moved(s.b)) for s in stitches)


def darted_pattern(pattern: Pattern, darts_by_panel: dict[str, Sequence[Dart]], label: str) -> Pattern:
    """``pattern`` with the darts cut into edge ``label`` of the panels named (panels without that edge are left
    as they are), its stitches moved onto the new edge indices and the darts' closing stitches added."""
    panels, stitches, closing = list(pattern.panels), tuple(pattern.stitches), []
    for k, p in enumerate(panels):
        darts = darts_by_panel.get(p.name, ())
        if not darts or label not in [e.label for e in p.edges]:
            continue
        cut, close = with_darts(p, label, darts)
        if close:
            stitches = shifted_edge_refs(stitches, p.name, edge(p, label).edge, len(cut.edges) - len(p.edges))
            panels[k], closing = cut, closing + list(close)
    return replace(pattern, panels=tuple(panels), stitches=stitches + tuple(closing))


def waist_darts(chest_half_m: float, hem_half_m: float, waist_girth_m: float, fit: str, waist_y_m: float,
                chest_y_m: float) -> tuple[tuple[Dart, ...], tuple[Dart, ...], float]:
    """The front's and the back's darts of a bodice cut ``hem_half_m`` wide (half a panel) at its waist seam, and
    the half width the sewn waist keeps: what is over the waist and its ease comes out in two darts per panel,
    side by side with the centre. A loose fit, or a waist already within its ease, gets none."""
    if fit not in WAIST_EASE_M:
        return (), (), hem_half_m
    sewn_half = max(0.25 * (waist_girth_m + WAIST_EASE_M[fit]), 0.0)
    width = hem_half_m - sewn_half
    if width < MIN_DART_WIDTH_M or chest_half_m <= 0.0:
        return (), (), hem_half_m
    front_point = chest_y_m - FRONT_DART_TOP_BELOW_CHEST_M
    back_point = waist_y_m + BACK_DART_LENGTH_M
    front = tuple(Dart(s * FRONT_DART_U_M, width, front_point) for s in (-1.0, 1.0))
    back = tuple(Dart(s * BACK_DART_U_M, width, back_point) for s in (-1.0, 1.0))
    return front, back, sewn_half
