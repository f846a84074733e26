"""The halter neckline: a front cut from the underarm up to the base of the neck, a back cut low and straight
across below the shoulder blades, and a strap from each of the front's two top ends round the back of the neck,
the two sewn to each other at the centre back (a real halter often ties there; ours is sewn closed, one band).
No shoulder seams: the neck carries the garment.

The openings follow from that construction: the neck (the front's top edge between the straps and the straps'
upper sides), the hem, and one loop we call ``armholes``: from one underarm up the front's armhole, along the
strap's lower side round the back of the neck, down the other armhole and back across the low back's top edge. A
band sewn to one edge loop at both ends splits it in two, so the two armholes and the bare back are one opening.

The strap is cut to the path it lies on (``strap_path``): from the front's top end up the side of the neck and
round the back of it at the height of the neck's base, out at the placement's clearance; the placement lays it
on that same path.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from pipeline.body.sections import torso_girth_m
from pipeline.pattern.library.common import BACK_ARC, FRONT_ARC, panel, relabel, stitch
from pipeline.pattern.library.straps import StrapCut, strap_panels
from pipeline.pattern.library.tops import BodiceCut
from pipeline.pattern.model import Pattern, PatternPanel, PatternStitch, Placement

HALTER_WIDTH_M = (0.028, 0.036)
"""The halter strap's width (the seed picks within it): wider than a spaghetti strap, it carries the whole
garment from the neck."""
HALTER_MESH_SCALE = 0.5
"""The strap is meshed at this fraction of the garment's edge length (three or four triangles across)."""
HALTER_EASE_M = -0.02
"""The strap is cut this much longer than its path, i.e. 2 cm shorter: the path is laid out at the clearance and
round the neck's section, and the settled strap rides up the back of the neck 1-2 cm and pulls in to it (cut 1 cm
longer, the front's top ends settled 49 mm under their cut; 2 cm shorter, 23 mm: a red halter top, seed 0)."""
BASE_BELOW_NECK_M = 0.075
"""The front's top ends (the straps' bases) sit this far below the body's neck base: beside the throat, over the
collarbones."""
RING_ABOVE_NECK_M = 0.005
"""The strap runs round the back of the neck this far above the body's neck base."""
FRONT_NECK_DROP_M = 0.035
"""The front's top edge between the straps dips this much at the centre front (a shallow scoop under the
throat)."""

FRONT_LINED_SCALE = 2.0
"""The front's stretch stiffness over its fabric's: a halter's front is lined (two layers). The front alone carries
the garment up to the straps' 3 cm bases: unlined, a halter dress's front stretched 19% above the underarm (up to
69% at the bases) and its underarm corners, with the back's top, settled 110 mm under their cut; lined, 11% and 81
mm (seed 0)."""


@dataclass(frozen=True)
class HalterCut:
    strap: StrapCut
    """The straps' inner edge (half the distance between them at the front), width and length (front base to the
    centre back)."""
    base_y_m: float
    """Height of the front's top ends."""
    ring_y_m: float
    """Height the strap runs round the back of the neck at."""
    back_top_half_m: float
    """Half the back's top edge: a quarter of the body's girth at the underarm seam's height less 1 cm (the back
    cut with the bodice's chest ease, its top edge, held only at the side seams, hung in a U to the waist: 18 cm
    under its cut at the centre back; cut to the body, 8 cm, with the strap interfaced)."""


def halter_front_panel(cut: BodiceCut, halter: HalterCut) -> PatternPanel:
    """The front: hem, side seams, then each side's armhole cut from the underarm in and up to the strap's base at
    the neck (``armhole_p``, ``strap_p``), the neckline between the straps (``neck_p`` / ``neck_m``), mirrored."""
    w_hem, w_c, y_hem, y_as = cut.hem_half_m, cut.chest_half_m, cut.hem_y_m, cut.armpit_seam_y_m
    x_i, x_o, y_t = halter.strap.inner_x_m, halter.strap.inner_x_m + halter.strap.width_m, halter.base_y_m
    y_cf = y_t - FRONT_NECK_DROP_M
    # the armhole runs from the underarm diagonally up to the strap, bowed in a little (a deeper scoop, leaving the
    # underarm level, settled the same: the underarm's drop is the front's stretch, not the edge straightening)
    arm_ctrl = ((x_o + 0.6 * (w_c - x_o), y_as + 0.25 * (y_t - y_as)),)
    neck_ctrl = ((x_i, y_t - 0.55 * FRONT_NECK_DROP_M), (0.55 * x_i, y_cf))
    right = [(-w_hem, y_hem), (w_hem, y_hem), (w_c, y_as), (x_o, y_t), (x_i, y_t), (0.0, y_cf)]
    left = [(-u, v) for u, v in reversed(right[2:-1])]
    labels = ["hem", "side_p", "armhole_p", "strap_p", "neck_p", "neck_m", "strap_m", "armhole_m", "side_m"]
    corners = right + left
    n = len(corners)
    mirror = lambda ctrl: tuple((-u, v) for u, v in reversed(ctrl))  # noqa: E731
    controls = {2: arm_ctrl, 4: neck_ctrl, 5: mirror(neck_ctrl), n - 2: mirror(arm_ctrl)}
    placement = {"arc": FRONT_ARC, "top_v_m": y_as, "max_abs_x_m": cut.max_abs_x_m, "ring": "torso",
                 "lined": FRONT_LINED_SCALE}
    return panel("front", corners, labels, Placement("torso", placement), controls)


def halter_back_panel(cut: BodiceCut, halter: HalterCut) -> PatternPanel:
    """The back: cut straight across at the underarm's height (below the shoulder blades), nothing above it, its
    top cut to the body's girth there (``HalterCut.back_top_half_m``): nothing holds a loose top edge to the back."""
    w_hem, y_hem, y_as = cut.hem_half_m, cut.hem_y_m, cut.armpit_seam_y_m
    w_top = min(halter.back_top_half_m, cut.chest_half_m)
    # narrower at the top than the front, the back's side is as long as the front's: its top a little lower
    side_m = float(np.hypot(cut.chest_half_m - w_hem, y_as - y_hem))
    y_top = y_hem + float(np.sqrt(side_m**2 - (w_top - w_hem) ** 2))
    corners = [(-w_hem, y_hem), (w_hem, y_hem), (w_top, y_top), (-w_top, y_top)]
    placement = {"arc": BACK_ARC, "top_v_m": y_as, "max_abs_x_m": cut.max_abs_x_m, "ring": "torso"}
    return panel("back", corners, ["hem", "side_p", "top", "side_m"], Placement("torso", placement))


def neck_ring(body, y_m: float) -> tuple[float, float, float]:
    """(centre Z, half width, half depth) of the body's neck section at height ``y_m``, grown by the placement's
    clearance (the ring the strap lies on; centred on X = 0 so both straps end at one centre back point)."""
    from pipeline.pattern.place import CLEARANCE_M

    v = body.vertices
    slab = v[(np.abs(v[:, 1] - y_m) < 0.008) & (np.abs(v[:, 0]) < 0.1)]
    z0, z1 = float(slab[:, 2].min()), float(slab[:, 2].max())
    return 0.5 * (z0 + z1), float(np.abs(slab[:, 0]).max()) + CLEARANCE_M, 0.5 * (z1 - z0) + CLEARANCE_M


def strap_path(body, start_m: np.ndarray, ring_y_m: float, samples: int = 97) -> np.ndarray:
    """[samples, 3] the strap's centre line from its front base ``start_m`` up the side of the neck and round the
    back of it to the centre back (X = 0) at ``ring_y_m``: the neck ring's ellipse from the angle facing the start
    to the back, eased in from the start over the first third; the height rises over the first half."""
    cz, a, b = neck_ring(body, ring_y_m)
    side = 1.0 if start_m[0] >= 0 else -1.0
    t = np.linspace(0.0, 1.0, samples)
    theta0 = np.arctan2((start_m[2] - cz) / b, side * start_m[0] / a)
    theta = theta0 + t * (-0.5 * np.pi - theta0)
    ring = np.stack([side * a * np.cos(theta), np.full(samples, ring_y_m), cz + b * np.sin(theta)], 1)
    w = _smoothstep(t / 0.35)[:, None]
    out = (1.0 - w) * start_m[None] + w * ring
    out[:, 1] = start_m[1] + (ring_y_m - start_m[1]) * _smoothstep(t / 0.5)
    return out


def _smoothstep(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def _front_base_point(body, x_m: float, y_m: float) -> np.ndarray:
    """Where the front's top end lies: on the body's front at (``x_m``, ``y_m``), out at the clearance."""
    from pipeline.pattern.place import CLEARANCE_M

    v = body.vertices
    near = v[(np.abs(v[:, 0] - x_m) < 0.012) & (np.abs(v[:, 1] - y_m) < 0.012)]
    return np.array([x_m, y_m, float(near[:, 2].max()) + CLEARANCE_M])


def path_length_m(body, path_m: np.ndarray) -> float:
    """Length of ``path_m`` once moved out of the body to the clearance (where it cuts a hollow's edge)."""
    from pipeline.pattern.place import CLEARANCE_M
    from pipeline.template.fitting import push_outside

    out = push_outside(body, path_m, CLEARANCE_M)
    return float(np.linalg.norm(np.diff(out, axis=0), axis=1).sum())


def halter_cut(body, cut: BodiceCut, rng) -> HalterCut:
    """Where the straps leave the front, how wide and how long they are, and how wide the back's top is, for
    ``cut``'s bodice on ``body``."""
    neck_y = float(body.measurements.heights_m["neck_base"])
    base_y, ring_y = neck_y - BASE_BELOW_NECK_M, neck_y + RING_ABOVE_NECK_M
    width = float(rng.uniform("strap", *HALTER_WIDTH_M))
    # the strap's middle leaves the front straight below the neck ring's side
    _, half_width, _ = neck_ring(body, ring_y)
    from pipeline.pattern.place import CLEARANCE_M

    x_mid = half_width - CLEARANCE_M
    start = _front_base_point(body, x_mid, base_y)
    length = path_length_m(body, strap_path(body, start, ring_y)) + HALTER_EASE_M
    strap = StrapCut(inner_x_m=float(x_mid - 0.5 * width), width_m=width, length_m=float(length))
    return HalterCut(strap=strap, base_y_m=float(base_y), ring_y_m=float(ring_y),
                     back_top_half_m=0.25 * (torso_girth_m(body.vertices, body.faces, cut.armpit_seam_y_m) - 0.04))


def halter_strap_panels(halter: HalterCut) -> tuple[PatternPanel, PatternPanel]:
    """(left, right): the spaghetti strips (pipeline.pattern.library.straps) cut to the halter's path, their
    front ends ``join_front``, their back ends ``join_cb`` (sewn to each other), the lower side an armhole."""
    out = []
    for strap, arm in zip(strap_panels(halter.strap), ("arm_l", "arm_r")):
        strap = relabel(strap, {arm: "armholes", "join_back": "join_cb"})
        # a halter strap is a doubled band, turned: interfaced, it holds its length under the whole garment's
        # weight (of the fabric's own stiffness, 3 cm of cotton stretched 18% and the front's top fell 85 mm)
        placement = Placement("halter", {"base_v_m": 0.0, "ring_y_m": halter.ring_y_m, "interfaced": True})
        out.append(replace(strap, placement=placement, mesh_scale=HALTER_MESH_SCALE))
    return out[0], out[1]


def halter_stitches(front: PatternPanel, back: PatternPanel, strap_l: PatternPanel,
                    strap_r: PatternPanel) -> tuple[PatternStitch, ...]:
    """Side seams, each strap's base to the front's top end on its side, and the two straps' ends at the centre
    back (the left strap's lower side meets the right one's lower side)."""
    return (
        stitch(front, "side_p", back, "side_m"),
        stitch(front, "side_m", back, "side_p"),
        stitch(strap_l, "join_front", front, "strap_p"),
        stitch(strap_r, "join_front", front, "strap_m"),
        stitch(strap_l, "join_cb", strap_r, "join_cb"),
    )


HALTER_OPENINGS = {"armhole_p": "armholes", "armhole_m": "armholes", "top": "armholes", "neck_p": "neck",
                   "neck_m": "neck"}


def halter_top_pattern(kind: str, bodice: BodiceCut, halter: HalterCut, design: dict | None = None) -> Pattern:
    """A halter top (or a halter dress's bodice): front, low back and the strap round the neck."""
    front, back = halter_front_panel(bodice, halter), halter_back_panel(bodice, halter)
    strap_l, strap_r = halter_strap_panels(halter)
    stitches = halter_stitches(front, back, strap_l, strap_r)
    panels = [relabel(front, HALTER_OPENINGS), relabel(back, HALTER_OPENINGS), strap_l, strap_r]
    return Pattern(kind, tuple(panels), stitches, dict(design or {}))


def place_halter_strap(panel: PatternPanel, uv_m: np.ndarray, base_uv: np.ndarray, base_xyz: np.ndarray,
                       body) -> np.ndarray:
    """A halter strap laid from the front's top end (its V = 0 end, where its partners are) along
    ``strap_path`` to the centre back: across its width along the front end's own line at the start, turning to
    vertical at the centre back (the lower side, +U on the left strap and -U on the right, down), so the two
    straps' ends start on one line."""
    length = float(panel.corners_m[:, 1].max())
    front = base_uv[:, 1] < 0.5 * length
    u, xyz = base_uv[front, 0], base_xyz[front]
    centre, du = xyz.mean(axis=0), u - u.mean()
    slope = (du[:, None] * (xyz - centre)).sum(axis=0) / max(float(du @ du), 1e-12)
    start = centre - u.mean() * slope
    path = strap_path(body, start, float(panel.placement.params["ring_y_m"]), 201)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
    along = np.clip(uv_m[:, 1] / length, 0.0, 1.0) * s[-1]
    point = np.stack([np.interp(along, s, path[:, k]) for k in range(3)], 1)
    side = 1.0 if start[0] >= 0 else -1.0
    end_across = np.array([0.0, -side * np.linalg.norm(slope), 0.0])
    w = (along / s[-1])[:, None]
    across = (1.0 - w) * slope[None] + w * end_across[None]
    across *= np.linalg.norm(slope) / np.maximum(np.linalg.norm(across, axis=1, keepdims=True), 1e-12)
    return point + uv_m[:, :1] * across
