"""Pockets as their own panels sewn onto the inside of a host panel: the patch pocket (three sides stitched, the
top open; on trousers' backs and a shirt's chest), the jeans back pocket (a pointed patch) and the cargo pocket (a
larger patch with a flap sewn above its mouth) and the pouch (kangaroo) pocket of hoodies and sweatshirts (sewn along
its top and bottom, with a back, its two slanted sides the hand openings). Each is drawn in its host's pattern
space, so it lands on the host where its outline says (see
``SewnOnSite`` and ``pipeline.pattern.place.place_on_host``); its open edge is the opening ``pocket_<name>`` (a
pouch's are ``pocket_<name>_l`` and ``_r``).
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
    return sew_on_chains(host, name, [chain_m], [free_m], [opening], layer)


def sew_on_chains(host: PatternPanel, name: str, chains_m: Sequence[Sequence[Sequence[float]]],
                  free_m: Sequence[Sequence[Sequence[float]]], openings: Sequence[str], layer: float = 1.0,
                  region_m: np.ndarray | None = None) -> tuple[PatternPanel, PatternPanel, tuple[PatternStitch, ...]]:
    """A panel sewn onto ``host`` along several stitch chains (host pattern metres), its outline running
    counter-clockwise through chain 0, the free corners ``free_m[0]``, chain 1, ``free_m[1]``...: the edges from
    chain i's end through ``free_m[i]`` to the next chain's start (the first's, after the last chain) are the
    opening ``openings[i]``. ``region_m`` is the host's region cut loose under it (default: the outline). Returns
    the host with one site holding every chain, the sewn-on panel, and one stitch per chain line."""
    corners: list[np.ndarray] = []
    labels: list[str] = []
    site_corners: list[np.ndarray] = []
    open_lines: list[int] = []
    edge_of_line: dict[int, int] = {}
    for i, (chain, free) in enumerate(zip(chains_m, free_m)):
        chain = np.asarray(chain, dtype=np.float64)
        free = np.asarray(free, dtype=np.float64).reshape(-1, 2)
        if site_corners:
            open_lines.append(len(site_corners) - 1)  # the site's line from the last chain's end to this start
        for k in range(len(chain) - 1):
            edge_of_line[len(site_corners) + k] = len(corners) + k
            labels.append(f"sewn_{len(corners) + k}")
        site_corners += list(chain)
        corners += list(chain) + list(free)
        labels += [openings[i]] * (len(free) + 1)
    corners_m = np.asarray(corners)
    open_edges = [k for k, label in enumerate(labels) if not label.startswith("sewn_")]
    sewn_on = panel(name, corners_m, labels, Placement("on", {"host": host.name, "layer": float(layer),
                                                             "open_edges": open_edges}))
    region = corners_m if region_m is None else np.asarray(region_m, dtype=np.float64)
    site = SewnOnSite(name, np.asarray(site_corners), region, tuple(open_lines))
    host = replace(host, sites=host.sites + (site,))
    stitches = tuple(PatternStitch(EdgeRef(name, edge), EdgeRef(host.name, -1, site.line_name(k)), reverse=False)
                     for k, edge in edge_of_line.items())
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


POUCH_BOTTOM_ABOVE_HEM_M = 0.04
"""A pouch (kangaroo) pocket's bottom seam sits this far above the front's hem."""
POUCH_HEIGHT_M = 0.18
"""... and its top seam this far above the bottom (hem + 22 cm)."""
POUCH_WIDTH_FRACTION = 0.6
"""Its bottom's width over the front's width on that row."""
POUCH_TOP_FRACTION = 0.7
"""Its top's width over its bottom's: the two sides slant in to the top, the hand openings."""
POUCH_REGION_MARGIN_M = 0.05
"""The front's region cut loose under the pouch reaches this far past the pouch's sides: it need only hold every
face below the top seam and above the bottom one that touches them, and a face past the slanted side's end is then
never left on the outside sheet."""


def pouch_pocket(host: PatternPanel, name: str, centre_u_m: float, bottom_v_m: float, height_m: float,
                 bottom_width_m: float, top_width_m: float
                 ) -> tuple[PatternPanel, list[PatternPanel], tuple[PatternStitch, ...]]:
    """A pouch pocket: a trapezoid sewn on along its bottom and its top (two chains), its slanted sides open as the
    hand openings ``pocket_<name>_l`` (pattern +U: the body's left on a front) and ``pocket_<name>_r``; and its
    back, the same outline, sewn to the loose side of the same two seams (``EdgeRef.under``).

    Why the back: a 2-manifold seam joins two sheets, so under each seam the front's fabric is cut loose (a slit,
    as under a patch pocket). Without the back, the two slits would run from one hand opening's corners to the
    other's and make both openings one boundary loop; the back closes both slits, so each hand opening is its own
    loop (the pouch's side and the back's), and the hand goes between the pouch and its back."""
    bottom, top = bottom_v_m, bottom_v_m + height_m
    bl, br = (centre_u_m - 0.5 * bottom_width_m, bottom), (centre_u_m + 0.5 * bottom_width_m, bottom)
    tl, tr = (centre_u_m - 0.5 * top_width_m, top), (centre_u_m + 0.5 * top_width_m, top)
    reach = 0.5 * bottom_width_m + POUCH_REGION_MARGIN_M
    region = np.array([(centre_u_m - reach, bottom), (centre_u_m + reach, bottom), (centre_u_m + reach, top),
                       (centre_u_m - reach, top)])
    openings = [f"pocket_{name}_l", f"pocket_{name}_r"]
    pocket_name = f"pocket_{name}"
    host, pouch, stitches = sew_on_chains(host, pocket_name, [[bl, br], [tr, tl]], [[], []], openings, layer=2.0,
                                          region_m=region)
    # the back and the front's loose layer make a tube round the hand's way (closed at both seams): the back is
    # meshed inside out, so the tube, and the whole garment, stay consistently oriented
    back = replace(pouch, name=f"{pocket_name}_back",
                   placement=replace(pouch.placement, params=dict(pouch.placement.params, layer=1.0, inside_out=True)))
    back_stitches = tuple(replace(s, a=replace(s.a, panel=back.name), b=replace(s.b, under=True)) for s in stitches)
    return host, [pouch, back], stitches + back_stitches


POUCH_ZIP_GAP_M = 0.03
"""A split pouch's inner seam stands this far off the zip (a stitch line kept clear of its host's outline by more
than a draft mesh's edge)."""


def half_pouch(host: PatternPanel, side: str, bottom_v_m: float, height_m: float, bottom_width_m: float,
               top_width_m: float) -> tuple[PatternPanel, PatternPanel, tuple[PatternStitch, ...]]:
    """One half of a pouch split by a zip, on a front half (``side`` ``l``: the +U half, from the centre front to
    the side; ``r``: the -U half): its top, its inner side ``POUCH_ZIP_GAP_M`` off the zip and its bottom sewn
    in one chain (as a patch pocket's three sides), its slanted outer side the hand opening ``pocket_pouch_<side>``.
    The widths are the whole pouch's."""
    sign = 1.0 if side == "l" else -1.0
    bottom, top = bottom_v_m, bottom_v_m + height_m
    inner, outer_bottom, outer_top = POUCH_ZIP_GAP_M, 0.5 * bottom_width_m, 0.5 * top_width_m
    chain = [(outer_top, top), (inner, top), (inner, bottom), (outer_bottom, bottom)]
    if side == "r":  # mirrored, and run the other way round so the outline stays counter-clockwise
        chain = [(-u, v) for u, v in reversed(chain)]
    name = f"pocket_pouch_{side}"
    return sew_on(host, name, chain, [], name)


def pouch_front(panels: Sequence[PatternPanel], stitches: Sequence[PatternStitch], hem_y_m: float
                ) -> tuple[tuple[PatternPanel, ...], tuple[PatternStitch, ...]]:
    """A top's panels with a pouch pocket across the belly: bottom seam ``POUCH_BOTTOM_ABOVE_HEM_M`` above the
    hem, ``POUCH_HEIGHT_M`` tall, its bottom ``POUCH_WIDTH_FRACTION`` of the front's width there, centred on the
    centre front; whole on a pullover's ``front``, split in two by a zip (``front_l`` / ``front_r``)."""
    from pipeline.pattern.place import row_extent

    by_name = {p.name: p for p in panels}
    bottom = hem_y_m + POUCH_BOTTOM_ABOVE_HEM_M
    fronts = [by_name["front"]] if "front" in by_name else [by_name["front_l"], by_name["front_r"]]
    rows = [row_extent(p, np.array([bottom])) for p in fronts]
    front_width = sum(float(hi[0] - lo[0]) for lo, hi in rows)
    width = POUCH_WIDTH_FRACTION * front_width
    extra: list[PatternPanel] = []
    new_stitches = list(stitches)
    if len(fronts) == 1:
        (lo, hi), = rows
        host, parts, sts = pouch_pocket(fronts[0], "pouch", 0.5 * float(hi[0] + lo[0]), bottom, POUCH_HEIGHT_M,
                                        width, POUCH_TOP_FRACTION * width)
        by_name[host.name] = host
        extra += parts
        new_stitches += sts
    else:
        for host, side in zip(fronts, "lr"):
            host, part, sts = half_pouch(host, side, bottom, POUCH_HEIGHT_M, width, POUCH_TOP_FRACTION * width)
            by_name[host.name] = host
            extra.append(part)
            new_stitches += sts
    return tuple(by_name[p.name] for p in panels) + tuple(extra), tuple(new_stitches)
