"""A belt: a long interfaced band round the waist, held at belt carriers by the side seams and closed at the front
with a buckle, cut shorter than the garment's girth there so it cinches the garment in.

Construction. A belt passes through its carriers; a mesh cannot thread one band through another and stay one piece,
so each carrier is a stitch: the belt is cut in two, a front half and a back half, and each half's two ends are sewn
across the belt's width onto a short vertical stitch line of the garment (``SewnOnSite``, as a pocket's sides are),
``CARRIER_INSET_M`` either side of each side seam. A whole front carries one front half, a round buckle (a stand-off
disc, as the buttons are: pipeline.pattern.library.closures) on it at the centre front; a front in two (an open
coat, a buttoned or double-breasted front) carries a quarter on each, the two sewn to each other at the centre
front, the buckle on the left quarter beside the join. Between the two halves' ends the belt goes under the carriers
at the side seams: 2 x the inset of the garment's own cloth shows there.

Cinch. Each half is cut ``k`` x the garment's width between its carriers, ``k`` < 1, so that the whole ring (the
halves and the cloth between them at the sides) is ``BELT_CINCH`` shorter than the garment's girth at the belt's
height (no tighter than the body's girth there plus ``BELT_EASE_M``); the half is placed stretched over that width
(``u_map``, pipeline.pattern.place.place_on_host) and, once sewn, pulls the carriers together: the garment's cloth
under it gathers in. It is interfaced (pipeline.pattern.sewing.interfacing_scale), so it holds its length and its
width and does not roll.

Openings. A half sewn on at its two ends is one boundary loop (its top edge, the carrier's loose side, its bottom
edge, the other carrier's loose side): ``belt_front`` and ``belt_back``.

Not built: a belt that slides through its carriers (ours is sewn at them), a carrier at the centre back (the back
half is held at its two side carriers), the overlapping end that passes through a real buckle (the buckle is a disc
on the belt; a front in two has its quarters butted and sewn), and a tied sash's knot (said in the design's notes).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from pipeline.pattern.library.common import edge, panel
from pipeline.pattern.model import Button, EdgeRef, Pattern, PatternPanel, PatternStitch, Placement, SewnOnSite

BELT_WIDTH_M = (0.035, 0.045)
"""The belt's width (the seed picks within it)."""
BELT_MESH_SCALE = 0.5
"""The belt is meshed at this fraction of the garment's edge length (two or three triangles across)."""
CARRIER_INSET_M = 0.035
"""Each carrier's stitch line sits this far inside its panel from the side seam (a stitch line kept off its host's
outline by about a draft mesh's edge)."""
BELT_CINCH = 0.12
"""The belt's ring is this much shorter than the garment's girth at its height. On the cloth engine (draft, seeds
0-4) the trench coat's cloth under it settles at 0.87 of its cut girth (0.82-0.84 of the unbelted coat's, which hangs
at 1.04-1.06 of its cut), the dress's at 0.89-0.91 (0.88-0.90 of the unbelted dress's): BENCHMARKS.md, "The belt"."""
BELT_EASE_M = 0.08
"""... and at least the body's girth there plus this: the garment's cloth gathered under the belt is several layers
thick (the dress's ring is this bound on seeds 1, 3 and 4: its cut 0.87-0.89 m round, the body 0.71 m at the belt)."""
BELT_ABOVE_HEM_M = 0.02
"""A belt on a bodice that ends at a waist seam (a dress) sits this far above it: its carriers' ends stay inside the
bodice."""
LOOSE_REACH_M = 0.05
"""The host's region cut loose under a belt half reaches this far above and below the belt: every host face that
touches a carrier line from inside is cut loose, however the mesher laid it."""
BUCKLE_RADIUS_M = 0.0065
"""The buckle's radius: a button's (pipeline.pattern.model.Button), whose rim ring the mesher fits inside a 3.2 cm
placket; a belt is at least 3.5 cm wide."""
BUCKLE_THICKNESS_M = 0.004
"""How far the buckle stands off the belt (a button's is 3 mm)."""
BUCKLE_FROM_JOIN_M = 0.03
"""The buckle's centre sits this far from the centre-front join, on the left quarter."""

FRONT_HOSTS = (("front",), ("front_l", "front_r"))
"""The fronts a belt's front is sewn onto: a whole front, or two fronts (the body's left, +U, then right)."""


@dataclass(frozen=True)
class BeltCut:
    bottom_y_m: float
    """Height of the belt's bottom edge (it is cut straight: its top is ``width_m`` above)."""
    width_m: float
    ring_m: float
    """The belt's own length round the body: the halves plus the garment's cloth between their carriers."""


def belt_cut(pattern: Pattern, body, waist_y_m: float, width_m: float) -> BeltCut:
    """Where the belt goes and how long its ring is: centred on ``waist_y_m`` (the body's natural waist), raised so
    its bottom is ``BELT_ABOVE_HEM_M`` above the hosts' lowest hem where they end at a waist seam."""
    hosts = [pattern.panel(n) for n in _host_names(pattern)]
    hem = max(float(p.corners_m[:, 1].min()) for p in hosts)
    bottom = max(waist_y_m - 0.5 * width_m, hem + BELT_ABOVE_HEM_M)
    centre = bottom + 0.5 * width_m
    garment = garment_girth_m(pattern, centre)
    ring = max((1.0 - BELT_CINCH) * garment, body_girth_m(body, centre) + BELT_EASE_M)
    return BeltCut(bottom_y_m=float(bottom), width_m=float(width_m), ring_m=float(min(ring, garment)))


def _host_names(pattern: Pattern) -> tuple[str, ...]:
    """The panels the belt is sewn onto: the front (or the two fronts), then the back."""
    names = {p.name for p in pattern.panels}
    fronts = next((f for f in FRONT_HOSTS if set(f) <= names), None)
    if fronts is None or "back" not in names:
        raise ValueError(f"pattern {pattern.kind}: no front and back to sew a belt onto")
    return fronts + ("back",)


def garment_girth_m(pattern: Pattern, y_m: float) -> float:
    """The garment's girth at height ``y_m``: the widths of its torso panels' rows there (a placket's too)."""
    from pipeline.pattern.place import row_extent, torso_params

    total = 0.0
    for p in pattern.panels:
        params = torso_params(p)
        if params is None or params.get("ring", "torso") != "torso" or p.placement.kind != "torso":
            continue
        lo, hi = row_extent(p, np.array([y_m]))
        if np.isfinite(lo[0]):
            total += float(hi[0] - lo[0])
    return total


def body_girth_m(body, y_m: float) -> float:
    """Tape girth of the body's torso at height ``y_m`` (the section's piece round the centre line: not an arm)."""
    from pipeline.body.sections import torso_girth_m

    return torso_girth_m(body.vertices, body.faces, float(y_m))


def belted(pattern: Pattern, body, waist_y_m: float, width_m: float) -> Pattern:
    """``pattern`` with a belt sewn on at ``waist_y_m``: a back half on ``back`` and a front half (or two quarters)
    on the front, each sewn at its carriers (see the module's docstring)."""
    cut = belt_cut(pattern, body, waist_y_m, width_m)
    names = _host_names(pattern)
    fronts, back = names[:-1], pattern.panel("back")
    y0, y1 = cut.bottom_y_m, cut.bottom_y_m + cut.width_m
    rows = np.array([y0, 0.5 * (y0 + y1), y1])
    spans = {n: _carrier_span(pattern.panel(n), rows, n) for n in names}
    covered = sum(b - a for a, b in spans.values())
    # the garment's own cloth the ring takes in at the sides, between a half's carrier and the next half's (a
    # placket between two front quarters is under the belt: the quarters are sewn to each other over it)
    sides = sum(_row_width_m(pattern.panel(n), 0.5 * (y0 + y1)) - (b - a) for n, (a, b) in spans.items())
    k = (cut.ring_m - sides) / covered
    if not 0.5 < k < 1.0:
        raise ValueError(f"pattern {pattern.kind}: a belt {k:.2f} x the garment's width between its carriers")
    by_name = {p.name: p for p in pattern.panels}
    extra: list[PatternPanel] = []
    stitches: list[PatternStitch] = list(pattern.stitches)
    host, half, sts = _half("belt_back", back, spans["back"], (True, True), y0, y1, k, "belt_back")
    by_name[host.name], extra, stitches = host, extra + [half], stitches + list(sts)
    if len(fronts) == 1:
        host, half, sts = _half("belt_front", by_name[fronts[0]], spans[fronts[0]], (True, True), y0, y1, k,
                                "belt_front")
        # a whole front's half runs on across the centre front: the buckle sits there
        centre_u = 0.5 * float(half.corners_m[:, 0].min() + half.corners_m[:, 0].max())
        half = replace(half, buttons=(Button(centre_u, 0.5 * (y0 + y1), BUCKLE_RADIUS_M, BUCKLE_THICKNESS_M),))
        by_name[host.name], extra, stitches = host, extra + [half], stitches + list(sts)
    else:
        # the body's left front (+U) is carried at its outer (+U) end, the right one at its -U end
        quarters = []
        for name, carried in zip(fronts, ((False, True), (True, False))):
            host, quarter, sts = _half(f"belt_{name}", by_name[name], spans[name], carried, y0, y1, k, "belt_front")
            by_name[host.name], stitches = host, stitches + list(sts)
            quarters.append(quarter)
        left, right = quarters
        left = replace(left, buttons=(_buckle(left, y0, y1),))
        stitches.append(PatternStitch(edge(left, "join"), edge(right, "join")))
        extra += [left, right]
    return replace(pattern, panels=tuple(by_name[p.name] for p in pattern.panels) + tuple(extra),
                   stitches=tuple(stitches))


def _row_width_m(host: PatternPanel, y_m: float) -> float:
    from pipeline.pattern.place import row_extent

    lo, hi = row_extent(host, np.array([y_m]))
    return float(hi[0] - lo[0])


def _carrier_span(host: PatternPanel, rows: np.ndarray, name: str) -> tuple[float, float]:
    """The host's U range the belt covers: between its carriers, ``CARRIER_INSET_M`` inside the side seams, over
    every row of the belt; a front half's centre end at its centre-front edge."""
    from pipeline.pattern.place import row_extent

    lo, hi = row_extent(host, rows)
    lo_m, hi_m = float(lo.max()), float(hi.min())
    if name == "front_l":
        return lo_m, hi_m - CARRIER_INSET_M
    if name == "front_r":
        return lo_m + CARRIER_INSET_M, hi_m
    return lo_m + CARRIER_INSET_M, hi_m - CARRIER_INSET_M


def _half(name: str, host: PatternPanel, span_m: tuple[float, float], carried: tuple[bool, bool], y0: float,
          y1: float, k: float, opening: str) -> tuple[PatternPanel, PatternPanel, tuple[PatternStitch, ...]]:
    """A belt piece over the host's ``span_m``, cut ``k`` x as long, sewn onto the host at the ends ``carried``
    (-U end, +U end) along vertical stitch lines across its width; an uncarried end is the ``join``."""
    a, b = span_m
    centre = 0.5 * (a + b)
    ua, ub = centre + k * (a - centre), centre + k * (b - centre)
    corners = [(ua, y0), (ub, y0), (ub, y1), (ua, y1)]
    ends = {"m": "carrier_m" if carried[0] else "join", "p": "carrier_p" if carried[1] else "join"}
    labels = [opening, ends["p"], opening, ends["m"]]
    # each carrier line runs as its belt end does (sewn start to start): up at the +U end, down at the -U end
    carriers = [(label, line) for label, line, sewn in (("carrier_p", [(b, y0), (b, y1)], carried[1]),
                                                        ("carrier_m", [(a, y1), (a, y0)], carried[0])) if sewn]
    region = np.array([(a, y0 - LOOSE_REACH_M), (b, y0 - LOOSE_REACH_M), (b, y1 + LOOSE_REACH_M),
                       (a, y1 + LOOSE_REACH_M)])
    open_edges = [i for i, label in enumerate(labels) if not label.startswith("carrier")]
    params = {"host": host.name, "layer": 1.0, "open_edges": open_edges, "interfaced": True,
              "u_map": ((ua, ub), (a, b))}
    piece = replace(panel(name, corners, labels, Placement("on", params)), mesh_scale=BELT_MESH_SCALE)
    site = _site(name, [line for _, line in carriers], region)
    host = replace(host, sites=host.sites + (site,))
    stitches = tuple(PatternStitch(edge(piece, label), EdgeRef(host.name, -1, site.line_name(k)), reverse=False)
                     for (label, _), k in zip(carriers, site.line_indices()))
    return host, piece, stitches


def _site(name: str, lines: Sequence[Sequence[tuple[float, float]]], region: np.ndarray) -> SewnOnSite:
    """One site holding each carrier line as its own chain (the step between them not sewn)."""
    corners = [pt for line in lines for pt in line]
    open_lines = tuple(2 * i + 1 for i in range(len(lines) - 1))
    return SewnOnSite(name, np.asarray(corners, dtype=np.float64), region, open_lines)


def _buckle(left: PatternPanel, y0: float, y1: float) -> Button:
    """The buckle: a disc on the left quarter, ``BUCKLE_FROM_JOIN_M`` from the join, across the belt's middle."""
    join = left.corners_m[left.edges[edge(left, "join").edge].start]
    return Button(float(join[0]) + BUCKLE_FROM_JOIN_M, 0.5 * (y0 + y1), BUCKLE_RADIUS_M, BUCKLE_THICKNESS_M)
