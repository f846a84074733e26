"""Pockets as their own panels sewn onto the inside of a host panel: the patch pocket (three sides stitched, the
top open; on trousers' backs and a shirt's chest), the jeans back pocket (a pointed patch) and the cargo pocket (a
larger patch with a flap sewn above its mouth). Each is drawn in its host's pattern space, so it lands on the host
where its outline says (see
``SewnOnSite`` and ``pipeline.pattern.place.place_on_host``); its open edge is the opening ``pocket_<name>``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from pipeline.pattern.library.common import panel
from pipeline.pattern.model import EdgeRef, PatternPanel, PatternStitch, Placement, SewnOnSite

FLAP_GAP_M = 0.04
"""A cargo flap's stitch line sits this far above the pocket's mouth (clear of the pocket's own stitch lines by
more than a draft mesh's edge, so no host triangle touches both)."""
FLAP_DROP_M = 0.07
"""How far a cargo flap hangs below its stitch line (it covers the pocket's mouth)."""


def sew_on(host: PatternPanel, name: str, chain_m: Sequence[Sequence[float]], free_m: Sequence[Sequence[float]],
           opening: str, layer: float = 1.0) -> tuple[PatternPanel, PatternPanel, tuple[PatternStitch, ...]]:
    """A panel sewn onto ``host`` along the stitch chain ``chain_m`` (host pattern metres); ``free_m`` are its
    remaining corners after the chain's end, back towards the chain's start (the edges through them are the
    opening). The outline chain + free corners must run counter-clockwise. Returns the host with the site, the
    sewn-on panel, and one stitch per chain line."""
    chain = np.asarray(chain_m, dtype=np.float64)
    corners = np.concatenate([chain, np.asarray(free_m, dtype=np.float64).reshape(-1, 2)])
    n_sewn = len(chain) - 1
    labels = [f"sewn_{k}" for k in range(n_sewn)] + [opening] * (len(corners) - n_sewn)
    sewn_on = panel(name, corners, labels, Placement("on", {"host": host.name, "layer": float(layer),
                                                           "open_edges": list(range(n_sewn, len(corners)))}))
    site = SewnOnSite(name, chain, corners)
    host = replace(host, sites=host.sites + (site,))
    stitches = tuple(PatternStitch(EdgeRef(name, k), EdgeRef(host.name, -1, site.line_name(k)), reverse=False)
                     for k in range(n_sewn))
    return host, sewn_on, stitches


def patch_pocket(host: PatternPanel, name: str, centre_u_m: float, top_v_m: float, width_m: float,
                 height_m: float, point_m: float = 0.0) -> tuple[PatternPanel, PatternPanel, tuple[PatternStitch, ...]]:
    """A patch pocket: left side, bottom (pointed by ``point_m`` at its middle, as on jeans' back pockets) and
    right side stitched; the top open; the panel and its opening are both ``pocket_<name>``."""
    u0, u1 = centre_u_m - 0.5 * width_m, centre_u_m + 0.5 * width_m
    bottom = top_v_m - height_m
    chain = [(u0, top_v_m), (u0, bottom + point_m)]
    if point_m > 0:
        chain.append((centre_u_m, bottom))
    chain += [(u1, bottom + point_m), (u1, top_v_m)]
    return sew_on(host, f"pocket_{name}", chain, [], f"pocket_{name}")


def flap(host: PatternPanel, name: str, centre_u_m: float, line_v_m: float, width_m: float,
         drop_m: float = FLAP_DROP_M) -> tuple[PatternPanel, PatternPanel, tuple[PatternStitch, ...]]:
    """A flap sewn along its top edge (right to left, so the flap hangs below the line), its sides and bottom
    free (``pocket_<name>``); laid over the pocket (second layer)."""
    u0, u1 = centre_u_m - 0.5 * width_m, centre_u_m + 0.5 * width_m
    chain = [(u1, line_v_m), (u0, line_v_m)]
    free = [(u0, line_v_m - drop_m), (u1, line_v_m - drop_m)]
    return sew_on(host, f"pocket_{name}", chain, free, f"pocket_{name}", layer=2.0)


def cargo_pocket(host: PatternPanel, name: str, centre_u_m: float, top_v_m: float, width_m: float,
                 height_m: float, with_flap: bool = True) -> tuple[PatternPanel, list[PatternPanel], tuple[PatternStitch, ...]]:
    """A cargo pocket: a large patch and, above its mouth, a flap that covers it."""
    host, pocket, stitches = patch_pocket(host, name, centre_u_m, top_v_m, width_m, height_m)
    panels = [pocket]
    if with_flap:
        host, flap_panel, flap_stitches = flap(host, f"{name}_flap", centre_u_m, top_v_m + FLAP_GAP_M,
                                               width_m + 0.01, FLAP_GAP_M + 0.03)
        panels.append(flap_panel)
        stitches += flap_stitches
    return host, panels, stitches


BACK_POCKET_M = {"patch": (0.14, 0.15, 0.0), "jeans": (0.135, 0.15, 0.02), "cargo": (0.14, 0.15, 0.0)}
"""Back pocket width, height and the point of its bottom (jeans' pentagon), metres."""
CARGO_POCKET_M = (0.16, 0.18)
CARGO_BELOW_CROTCH_M = 0.09
"""A cargo pocket's mouth sits about a hand's width below the body's crotch (its flap's line 4 cm above it)."""
CARGO_OUTSEAM_SHIFT_M = 0.07
"""Cargo trousers' outseam is cut this far towards the back of the leg below the crotch line
(``TrouserCut.outseam_shift_m``), so the pocket sewn onto the front panel lies over the side of the thigh and
reaches round to just behind the body's side line, where a real cargo pocket is sewn across the outseam."""
CARGO_OUTSEAM_MARGIN_M = 0.02
"""The cargo pocket's back edge stays this far in front of the (shifted) outseam (its flap, 1 cm wider, then ends
1.5 cm inside the panel's edge: a stitch line may not touch its host's outline)."""
POCKET_BELOW_TOP_M = 0.065
"""A back pocket's mouth below the panel's top (the waistband seam)."""


CHEST_POCKET_M = (0.11, 0.13)
"""A shirt's chest pocket, width and height."""
CHEST_POCKET_CENTRE_U_M = 0.095
"""Its centre, this far from the centre front on the body's left (a placket's edge is 1.6 cm off the centre)."""
CHEST_POCKET_ABOVE_ARMHOLE_M = 0.03
"""Its mouth, this far above the height where the side seam meets the armhole."""


def chest_pocket(panels: Sequence[PatternPanel], stitches: Sequence[PatternStitch], armpit_seam_y_m: float
                 ) -> tuple[tuple[PatternPanel, ...], tuple[PatternStitch, ...]]:
    """A top's panels with a patch pocket sewn onto the left chest of its front (``front_l`` of a top with a
    placket or an opening, else ``front``): the opening ``pocket_chest``."""
    by_name = {p.name: p for p in panels}
    host = by_name["front_l"] if "front_l" in by_name else by_name["front"]
    width, height = CHEST_POCKET_M
    host, pocket, sts = patch_pocket(host, "chest", CHEST_POCKET_CENTRE_U_M,
                                     armpit_seam_y_m + CHEST_POCKET_ABOVE_ARMHOLE_M, width, height)
    by_name[host.name] = host
    return tuple(by_name[p.name] for p in panels) + (pocket,), tuple(stitches) + sts


def trouser_pockets(panels: Sequence[PatternPanel], stitches: Sequence[PatternStitch], style: str, crotch_y_m: float,
                    cargo_scale: float = 1.0) -> tuple[tuple[PatternPanel, ...], tuple[PatternStitch, ...]]:
    """Trousers' panels with pockets sewn on: back patch pockets on ``back_l``/``back_r`` (pointed for
    ``jeans``), and for ``cargo`` a flapped cargo pocket on each front leg's outer thigh."""
    by_name = {p.name: p for p in panels}
    extra: list[PatternPanel] = []
    new_stitches = list(stitches)
    width, height, point = BACK_POCKET_M[style]
    for side in "lr":
        host = by_name[f"back_{side}"]
        top_v = float(host.corners_m[:, 1].max())
        top_u = host.corners_m[np.abs(host.corners_m[:, 1] - top_v) < 1e-9, 0]
        side_u = top_u[np.argmax(np.abs(top_u))]
        host, pocket, sts = patch_pocket(host, f"back_{side}", 0.52 * float(side_u), top_v - POCKET_BELOW_TOP_M,
                                         width, height, point)
        by_name[host.name] = host
        extra.append(pocket)
        new_stitches += sts
        if style != "cargo":
            continue
        host = by_name[f"front_{side}"]
        w, h = CARGO_POCKET_M[0] * cargo_scale, CARGO_POCKET_M[1] * cargo_scale
        top = crotch_y_m - CARGO_BELOW_CROTCH_M
        # the outseam is the panel's edge furthest from U = 0 on the leg rows (the flap's too); keep the pocket
        # just inside it
        out_u = _outseam_u(host, top - h, top + FLAP_GAP_M)
        centre = float(np.sign(out_u)) * (abs(out_u) - 0.5 * w - CARGO_OUTSEAM_MARGIN_M)
        host, parts, sts = cargo_pocket(host, f"cargo_{side}", centre, top, w, h)
        by_name[host.name] = host
        extra += parts
        new_stitches += sts
    return tuple(by_name[p.name] for p in panels) + tuple(extra), tuple(new_stitches)


def _outseam_u(host: PatternPanel, v_lo_m: float, v_hi_m: float) -> float:
    """The U of the host's outline edge furthest from the centre seam over rows v_lo..v_hi (the nearest to
    U = 0 of the furthest points, so the whole height range is covered)."""
    from pipeline.pattern.place import row_extent

    v = np.linspace(v_lo_m, v_hi_m, 9)
    lo, hi = row_extent(host, v)
    sign = 1.0 if abs(hi).min() > abs(lo).min() else -1.0
    return float(hi.min()) if sign > 0 else float(lo.max())
