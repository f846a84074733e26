"""Lifting flat panels around the body before sewing, close to where they will sit, so stitches start a few
centimetres apart and close in a few frames (flat panels hung in front of a body take hundreds).

Pattern V is world height for torso panels and distance along the limb for limb panels. Each row of a panel is
laid along an arc: torso panels on an ellipse around the body's section at that height (grown to the garment's
girth there), limb panels on a circle around the arm's or leg's axis. A panel names the arc it covers (the
angles its row ends map to), so the two edges of a side seam land on the same point. Above ``top_v_m`` the rows
keep the scale of that row and are drawn in towards the body (a bodice's shoulders go over the shoulders).
Folds are laid as a radial zig-zag: the pleat's fabric goes out and back, a real fold in the start shape.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from pipeline.pattern.model import Pattern, PatternPanel

CLEARANCE_M = 0.012
"""Gap kept between the placed cloth and the skin (the cloth's contact thickness is a few millimetres)."""
ARC_SAMPLES = 721
PLEAT_DEPTH_FRACTION = 0.45
"""A fold's zig-zag reaches out this fraction of the folded width."""


def row_extent(panel: PatternPanel, v_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Leftmost and rightmost pattern U of the panel's outline on each row ``v_m``."""
    outline = panel.outline()
    a, b = outline, np.roll(outline, -1, axis=0)
    lo = np.full(len(v_m), np.inf)
    hi = np.full(len(v_m), -np.inf)
    for (u0, v0), (u1, v1) in zip(a, b):
        dv = v1 - v0
        if abs(dv) < 1e-12:
            inside = np.abs(v_m - v0) < 1e-9
            lo[inside] = np.minimum(lo[inside], min(u0, u1))
            hi[inside] = np.maximum(hi[inside], max(u0, u1))
            continue
        t = (v_m - v0) / dv
        hit = (t >= -1e-9) & (t <= 1 + 1e-9)
        u = u0 + t * (u1 - u0)
        lo[hit] = np.minimum(lo[hit], u[hit])
        hi[hit] = np.maximum(hi[hit], u[hit])
    return lo, hi


def folded_width(panel: PatternPanel, u_m: np.ndarray) -> np.ndarray:
    """Pattern U minus the folded-under fabric to its left (the width a row takes once its pleats are laid)."""
    out = np.array(u_m, dtype=np.float64)
    for fold in panel.folds:
        width = fold.u_to_m - fold.u_from_m
        out -= np.clip(u_m - fold.u_from_m, 0.0, width)
    return out


def fold_offset_m(panel: PatternPanel, u_m: np.ndarray) -> np.ndarray:
    """Outward offset of the zig-zag that lays each fold: a tent over the folded fabric."""
    out = np.zeros(len(u_m))
    for fold in panel.folds:
        width = fold.u_to_m - fold.u_from_m
        t = np.clip((u_m - fold.u_from_m) / width, 0.0, 1.0)
        out += PLEAT_DEPTH_FRACTION * width * (1.0 - np.abs(2.0 * t - 1.0))
    return out


class Ellipse:
    """An ellipse in the XZ plane with a lookup from arc length to point."""

    def __init__(self, cx: float, cz: float, a: float, b: float) -> None:
        self.cx, self.cz, self.a, self.b = cx, cz, a, b

    def perimeter(self) -> float:
        a, b = self.a, self.b
        h = ((a - b) / (a + b)) ** 2
        return float(np.pi * (a + b) * (1 + 3 * h / (10 + np.sqrt(4 - 3 * h))))

    def scaled_to(self, perimeter_m: float) -> "Ellipse":
        k = perimeter_m / self.perimeter()
        return Ellipse(self.cx, self.cz, self.a * k, self.b * k)

    def points_between(self, theta0: float, theta1: float, fraction: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Points (x, z) and outward normals at ``fraction`` of the arc length from angle theta0 to theta1."""
        t = np.linspace(theta0, theta1, ARC_SAMPLES)
        x, z = self.a * np.cos(t), self.b * np.sin(t)
        s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(z)))])
        angle = np.interp(np.clip(fraction, 0.0, 1.0) * s[-1], s, t)
        px, pz = self.cx + self.a * np.cos(angle), self.cz + self.b * np.sin(angle)
        nx, nz = self.b * np.cos(angle), self.a * np.sin(angle)
        norm = np.hypot(nx, nz)
        return np.stack([px, pz], 1), np.stack([nx / norm, nz / norm], 1)


def body_ellipse(body, y_m: float, max_abs_x_m: float) -> Ellipse:
    """The box-fitted ellipse of the body's slab at height ``y_m`` (arms and hands past ``max_abs_x_m`` left out),
    grown by the clearance."""
    v = body.vertices
    slab = v[(np.abs(v[:, 1] - y_m) < 0.012) & (np.abs(v[:, 0]) < max_abs_x_m)]
    if len(slab) < 8:
        slab = v[np.abs(v[:, 1] - y_m) < 0.03]
    x_half = float(np.abs(slab[:, 0]).max())
    z0, z1 = float(slab[:, 2].min()), float(slab[:, 2].max())
    # the box's corners poke out of an inscribed ellipse: sqrt(2) reaches them
    grow = 1.1
    return Ellipse(0.0, 0.5 * (z0 + z1), grow * x_half + CLEARANCE_M, grow * 0.5 * (z1 - z0) + CLEARANCE_M)


def torso_params(panel: PatternPanel) -> dict | None:
    """The torso placement parameters of a torso panel or of a blended one's upper part; None for limbs."""
    if panel.placement.kind == "torso":
        return panel.placement.params
    if panel.placement.kind == "blend":
        return panel.placement.params["torso"]
    return None


def _torso_girth(pattern: Pattern, ring: str, v_m: np.ndarray) -> np.ndarray:
    total = np.zeros(len(v_m))
    for panel in pattern.panels:
        params = torso_params(panel)
        if params is not None and params.get("ring", "torso") == ring:
            top = params.get("top_v_m", np.inf)
            lo, hi = row_extent(panel, np.minimum(v_m, top))
            width = folded_width(panel, hi) - folded_width(panel, lo)
            total += np.where(np.isfinite(width), width, 0.0)
    return total


def place_torso(pattern: Pattern, panel: PatternPanel, uv_m: np.ndarray, body) -> np.ndarray:
    params = panel.placement.params
    theta0, theta1 = params["arc"]
    top = params.get("top_v_m", np.inf)
    max_abs_x = params.get("max_abs_x_m", 0.35)
    ring = params.get("ring", "torso")
    u, v = uv_m[:, 0], uv_m[:, 1]
    v_row = np.minimum(v, top)
    lo, hi = row_extent(panel, v_row)
    u_eff, lo_eff, hi_eff = folded_width(panel, u), folded_width(panel, lo), folded_width(panel, hi)
    fraction = (u_eff - lo_eff) / np.maximum(hi_eff - lo_eff, 1e-9)
    out = np.zeros((len(uv_m), 3))
    rows = np.unique(np.round(v_row, 4))
    girth = dict(zip(rows, _torso_girth(pattern, ring, rows)))
    for y in rows:
        sel = np.abs(np.round(v_row, 4) - y) < 1e-9
        ellipse = body_ellipse(body, float(y), max_abs_x)
        if girth[y] > ellipse.perimeter():
            ellipse = ellipse.scaled_to(girth[y])
        xz, normal = ellipse.points_between(theta0, theta1, fraction[sel])
        offset = fold_offset_m(panel, u[sel])[:, None]
        out[sel, 0] = xz[:, 0] + offset[:, 0] * normal[:, 0]
        out[sel, 2] = xz[:, 1] + offset[:, 0] * normal[:, 1]
    out[:, 1] = v
    above = v > top
    if np.any(above):
        out[above] = _draw_in(body, out[above])
    return out


def _draw_in(body, points: np.ndarray, steps: int = 24) -> np.ndarray:
    """Move each point along Z towards the body's mid-plane until it meets the clearance band (or the plane)."""
    query = body.distance_query()
    cz = 0.0
    z = points[:, 2]
    ts = np.linspace(0.0, 1.0, steps)
    candidates = np.repeat(points[None], steps, axis=0)
    candidates[:, :, 2] = z[None] + ts[:, None] * (np.sign(z) * 0.006 - z)[None]
    d = query.signed_distance(candidates.reshape(-1, 3)).reshape(steps, -1)
    first_close = np.argmax(d < 1.3 * CLEARANCE_M, axis=0)
    none_close = ~np.any(d < 1.3 * CLEARANCE_M, axis=0)
    index = np.where(none_close, steps - 1, np.maximum(first_close - 1, 0))
    return candidates[index, np.arange(len(points))]


def limb_axis(body, limb: str) -> tuple[np.ndarray, np.ndarray]:
    """Start point and unit direction of a limb (``arm_l`` shoulder -> wrist, ``leg_l`` hip -> ankle)."""
    side = limb[-1]
    if limb.startswith("arm"):
        a, b = body.landmarks[f"shoulder_{side}"], body.landmarks[f"wrist_{side}"]
    else:
        a, b = body.landmarks[f"hip_{side}"], body.landmarks[f"ankle_{side}"]
    d = (b - a) / np.linalg.norm(b - a)
    return a, d


def place_limb(panel: PatternPanel, uv_m: np.ndarray, body) -> np.ndarray:
    """Rows around the limb's axis. ``axis_v_m`` is the pattern V at the limb's start point (shoulder / hip
    joint); V decreases down the limb. ``arc`` gives the angles (about the axis, 0 = the limb's top or front,
    positive towards ``side_dir``) that the row's ends map to."""
    params = panel.placement.params
    start, d = limb_axis(body, params["limb"])
    ref = np.asarray(params.get("ref_dir", (0.0, 1.0, 0.0)), dtype=np.float64)
    e0 = ref - (ref @ d) * d
    e0 /= np.linalg.norm(e0)
    e1 = np.cross(-d, e0)
    if params.get("flip", False):
        e1 = -e1
    theta0, theta1 = params["arc"]
    min_radius = params.get("min_radius_m", 0.06)
    u, v = uv_m[:, 0], uv_m[:, 1]
    # a sleeve cap's rows keep the underarm row's scale: the cap stays an open, slanted rim
    lo, hi = row_extent(panel, np.minimum(v, params.get("top_v_m", np.inf)))
    fraction = (u - lo) / np.maximum(hi - lo, 1e-9)
    width = hi - lo
    full_circle = abs(theta1 - theta0) / (2 * np.pi)
    radius = np.maximum(width / max(full_circle, 1e-6) / (2 * np.pi), min_radius)
    angle = theta0 + fraction * (theta1 - theta0)
    centre = start[None] + (params["axis_v_m"] - v)[:, None] * d[None]
    return centre + radius[:, None] * (np.cos(angle)[:, None] * e0[None] + np.sin(angle)[:, None] * e1[None])


def place_panels(pattern: Pattern, meshes: Sequence, body) -> list[np.ndarray]:
    """3D start positions of every panel's mesh vertices, outside the body by the clearance."""
    from pipeline.template.fitting import push_outside

    from pipeline.pattern.attach import ATTACHED, place_attached

    placed: list[np.ndarray | None] = []
    for panel, mesh in zip(pattern.panels, meshes):
        kind = panel.placement.kind
        if kind in ATTACHED:
            placed.append(None)  # laid from its partners once they are placed (below)
            continue
        if kind == "torso":
            xyz = place_torso(pattern, panel, mesh.uv_m, body)
        elif kind == "limb":
            xyz = place_limb(panel, mesh.uv_m, body)
        elif kind == "blend":
            xyz = _place_blend(pattern, panel, mesh.uv_m, body)
        else:
            raise ValueError(f"panel {panel.name}: unknown placement {kind!r}")
        placed.append(push_outside(body, xyz, CLEARANCE_M))
    # collars, cuffs and hoods start from where the edges they are sewn to were laid (in pattern order: a cuff on
    # a sleeve, a hood on the neckline)
    for i, (panel, mesh) in enumerate(zip(pattern.panels, meshes)):
        if placed[i] is None:
            placed[i] = push_outside(body, place_attached(pattern, i, meshes, placed, body), CLEARANCE_M)
    return placed


def _place_blend(pattern: Pattern, panel: PatternPanel, uv_m: np.ndarray, body) -> np.ndarray:
    """Torso placement above ``blend_v_m[1]``, limb placement below ``blend_v_m[0]``, mixed between (trousers:
    the seat above the crotch, the legs below)."""
    from dataclasses import replace

    params = panel.placement.params
    torso = replace(panel, placement=replace(panel.placement, kind="torso", params=params["torso"]))
    limb = replace(panel, placement=replace(panel.placement, kind="limb", params=params["limb"]))
    upper = place_torso(pattern, torso, uv_m, body)
    lower = place_limb(limb, uv_m, body)
    lo, hi = params["blend_v_m"]
    w = np.clip((uv_m[:, 1] - lo) / (hi - lo), 0.0, 1.0)[:, None]
    return w * upper + (1.0 - w) * lower
