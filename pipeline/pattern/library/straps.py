"""Strap necklines: a bodice cut straight across the bust (no shoulders), held up by spaghetti straps sewn on as
their own panels. A strapless bodice is this one without the straps; on the cloth engine it slid down to the hips
(without boning nothing holds it up, even cut 12 cm under the chest girth), so "strapless" is sewn with the straps
(pipeline.pattern.design says so in ``notes``).

The front's top edge rises from the side seam's top to the strap, then runs down to the centre front (a shallow
V); the back's is lower and flatter. A strap is a narrow strip from the front's top edge over the shoulder to the
back's, its length taken over the body's shoulder at the strap's place (the convex path a strap bridges, plus
ease). A strap a centimetre or two wide is meshed finer than the garment (``STRAP_MESH_SCALE``), so it is more
than one triangle across and can bend over the shoulder without shearing its triangles flat.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from pipeline.pattern.library.common import BACK_ARC, FRONT_ARC, panel, relabel, stitch
from pipeline.pattern.library.tops import BodiceCut
from pipeline.pattern.model import Pattern, PatternPanel, PatternStitch, Placement

SPAGHETTI_WIDTH_M = (0.015, 0.022)
"""A spaghetti strap's width (the seed picks within it)."""
STRAP_MESH_SCALE = 0.4
STRAP_EASE_M = 0.01
"""A strap is cut this much longer than the path over the shoulder (it rests on the shoulder, not taut)."""
STRAP_INSET_M = 0.012
"""The strap's inner edge sits this far out from the neckline's half width at the side neck points."""
FRONT_TOP_RISE_M = 0.085
"""The front's top edge at the strap, above the side seam's top (about the armpit: just over the bust)."""
FRONT_CF_RISE_M = 0.035
"""The front's top edge at the centre front, above the side seam's top (the V between the busts)."""
BACK_TOP_RISE_M = 0.06
BACK_CF_RISE_M = 0.05


@dataclass(frozen=True)
class StrapCut:
    inner_x_m: float
    """Half the distance between the straps' inner edges."""
    width_m: float
    length_m: float


def strap_bodice_panel(name: str, cut: BodiceCut, front: bool, straps: StrapCut) -> PatternPanel:
    """Front or back: hem, side seams, then the top edge: ``armhole_p`` up to the strap, ``strap_p`` (the strap's
    base), ``neck_p`` to the centre, and their mirror images."""
    w_hem, w_c, y_hem, y_as = cut.hem_half_m, cut.chest_half_m, cut.hem_y_m, cut.armpit_seam_y_m
    y_t = y_as + (FRONT_TOP_RISE_M if front else BACK_TOP_RISE_M)
    y_cf = y_as + (FRONT_CF_RISE_M if front else BACK_CF_RISE_M)
    x_i, x_o = straps.inner_x_m, straps.inner_x_m + straps.width_m
    # out of the side seam level (the armhole's bottom), then up to the strap
    arm_ctrl = ((x_o + 0.4 * (w_c - x_o), y_as),)
    right = [(-w_hem, y_hem), (w_hem, y_hem), (w_c, y_as), (x_o, y_t), (x_i, y_t), (0.0, y_cf)]
    left = [(-u, v) for u, v in reversed(right[2:-1])]
    labels = ["hem", "side_p", "armhole_p", "strap_p", "neck_p", "neck_m", "strap_m", "armhole_m", "side_m"]
    corners = right + left
    n = len(corners)
    controls = {2: arm_ctrl, n - 2: tuple((-u, v) for u, v in reversed(arm_ctrl))}
    placement = {"arc": FRONT_ARC if front else BACK_ARC, "top_v_m": y_as, "max_abs_x_m": cut.max_abs_x_m,
                 "ring": "torso"}
    return panel(name, corners, labels, Placement("torso", placement), controls)


def over_shoulder_m(body, x_m: float, y_front_m: float, y_back_m: float) -> float:
    """Length of the shortest convex path over the body's shoulder in the plane |X| = ``x_m``, from the front at
    height ``y_front_m`` to the back at ``y_back_m`` (what a strap lying over the shoulder spans: it bridges the
    hollows), out at the placement's clearance."""
    from scipy.spatial import ConvexHull

    from pipeline.pattern.place import CLEARANCE_M

    v = body.vertices
    low = min(y_front_m, y_back_m) - 0.03
    slab = v[(np.abs(np.abs(v[:, 0]) - x_m) < 0.01) & (v[:, 1] > low) & (v[:, 1] < body.landmarks["neck_top"][1])]
    zy = slab[:, [2, 1]]
    hull = zy[ConvexHull(zy).vertices]  # counter-clockwise in (z, y): from the front (+z) up over the top
    front = int(np.argmin(np.where(hull[:, 0] > np.median(hull[:, 0]), np.abs(hull[:, 1] - y_front_m), np.inf)))
    back = int(np.argmin(np.where(hull[:, 0] < np.median(hull[:, 0]), np.abs(hull[:, 1] - y_back_m), np.inf)))
    path = hull[np.arange(front, front + (back - front) % len(hull) + 1) % len(hull)]
    # grown by the clearance all round: the path's turn over the shoulder is about half a circle
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum() + np.pi * CLEARANCE_M)


def strap_cut(body, cut: BodiceCut, rng) -> StrapCut:
    """Where the straps sit and how long they are, for ``cut``'s bodice on ``body``."""
    inner = cut.neck_x_m + STRAP_INSET_M
    width = rng.uniform("strap", *SPAGHETTI_WIDTH_M)
    y_as = cut.armpit_seam_y_m
    length = over_shoulder_m(body, inner + 0.5 * width, y_as + FRONT_TOP_RISE_M, y_as + BACK_TOP_RISE_M)
    return StrapCut(inner_x_m=float(inner), width_m=float(width), length_m=float(length + STRAP_EASE_M))


def strap_panels(straps: StrapCut) -> tuple[PatternPanel, PatternPanel]:
    """(left, right): strips from the front's top edge (V = 0, ``join_front``) to the back's (``join_back``),
    their sides the arm and neck openings (the left strap's +U side faces the arm)."""
    w, length = 0.5 * straps.width_m, straps.length_m
    corners = [(-w, 0.0), (w, 0.0), (w, length), (-w, length)]
    out = []
    for name, labels in (("strap_l", ["join_front", "arm_l", "join_back", "neck"]),
                         ("strap_r", ["join_front", "neck", "join_back", "arm_r"])):
        p = panel(name, corners, labels, Placement("strap", {"base_v_m": 0.0}))
        out.append(replace(p, mesh_scale=STRAP_MESH_SCALE))
    return out[0], out[1]


def strap_stitches(front: PatternPanel, back: PatternPanel, strap_l: PatternPanel,
                   strap_r: PatternPanel) -> tuple[PatternStitch, ...]:
    """Each strap's ends to the front's and the back's strap bases (the body's left: the front's +U side, the
    back's -U side)."""
    return (
        stitch(strap_l, "join_front", front, "strap_p"),
        stitch(strap_l, "join_back", back, "strap_m"),
        stitch(strap_r, "join_front", front, "strap_m"),
        stitch(strap_r, "join_back", back, "strap_p"),
    )


STRAP_OPENINGS = {"armhole_p": "arm_l", "armhole_m": "arm_r", "neck_p": "neck", "neck_m": "neck"}
"""The front's top edges as openings (the back's arm labels swap: its -U side is the body's left)."""


def strap_top_pattern(kind: str, bodice: BodiceCut, straps: StrapCut, design: dict | None = None) -> Pattern:
    """A camisole-style bodice: front and back sewn at the sides, with two spaghetti straps."""
    front = strap_bodice_panel("front", bodice, True, straps)
    back = strap_bodice_panel("back", bodice, False, straps)
    strap_l, strap_r = strap_panels(straps)
    stitches = [stitch(front, "side_p", back, "side_m"), stitch(front, "side_m", back, "side_p")]
    stitches += strap_stitches(front, back, strap_l, strap_r)
    front_map, back_map = STRAP_OPENINGS, dict(STRAP_OPENINGS, armhole_p="arm_r", armhole_m="arm_l")
    panels = [relabel(front, front_map), relabel(back, back_map), strap_l, strap_r]
    return Pattern(kind, tuple(panels), tuple(stitches), dict(design or {}))
