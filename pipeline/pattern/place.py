"""Lifting flat panels around the body before sewing, close to where they will sit, so stitches start a few
centimetres apart and close in a few frames (flat panels hung in front of a body take hundreds).

Pattern V is world height for torso panels and distance along the limb for limb panels. Each row of a panel is
laid along an arc: torso panels on an ellipse around the body's section at that height (grown to the garment's
girth there), limb panels on a circle around the arm's or leg's axis. A panel names the arc it covers (the
angles its row ends map to), so the two edges of a side seam land on the same point. Above ``top_v_m`` the rows
keep the scale of that row and are drawn in towards the body (a bodice's shoulders go over the shoulders); below
``bottom_v_m`` they are laid as that row, at their own height (a flared skirt's curved hem dips below its side
corners: its middle rows, laid on their own narrow extent, would be stretched round the whole arc).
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
FOLD_LAYER_HALF_GAP_M = 0.0015
"""How far a fold's two layers are laid apart along the row, each way, midway up the zig-zag: laid on top of each
other, a pair of mesh points mirrored about the fold's centre lands on one point, and a triangle across the crest
has no area (the cloth engine drops it and then miscounts the bending edges)."""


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


def torso_row_span(pattern: Pattern, panel: PatternPanel, v_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The U range a torso panel's rows are laid over on its arc: the row's own extent; with ``span: mirrored``
    (a wrap's fronts, each covering part of a front symmetric about U = 0) the whole front's, -M..M with M the
    row's farthest U from the centre; with ``span_with`` (a yoke and the back below its slanted seam) the joint
    extent of the panel and the panels named, drawn in the same pattern space."""
    lo, hi = row_extent(panel, v_m)
    params = torso_params(panel)
    if params.get("span") == "mirrored":
        far = np.maximum(np.abs(lo), np.abs(hi))
        return -far, far
    for name in params.get("span_with", ()):
        other_lo, other_hi = row_extent(pattern.panel(name), v_m)
        lo, hi = np.minimum(lo, other_lo), np.maximum(hi, other_hi)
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


def fold_side_offset_m(panel: PatternPanel, u_m: np.ndarray) -> np.ndarray:
    """Offset along the row that parts a fold's two layers: zero at the fold's base and crest, so the zig-zag's
    ends stay where ``fold_offset_m`` puts them; opposite signs on the way out and on the way back."""
    out = np.zeros(len(u_m))
    for fold in panel.folds:
        t = np.clip((u_m - fold.u_from_m) / (fold.u_to_m - fold.u_from_m), 0.0, 1.0)
        out += FOLD_LAYER_HALF_GAP_M * np.sin(np.pi * (2.0 * t - 1.0))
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


def layout_rows(params: dict, v_m: np.ndarray) -> np.ndarray:
    """The row each point of a torso panel is laid as: its own, clipped to ``bottom_v_m`` .. ``top_v_m``."""
    return np.clip(v_m, params.get("bottom_v_m", -np.inf), params.get("top_v_m", np.inf))


def _torso_girth(pattern: Pattern, ring: str, v_m: np.ndarray) -> np.ndarray:
    total = np.zeros(len(v_m))
    for panel in pattern.panels:
        params = torso_params(panel)
        if params is not None and params.get("ring", "torso") == ring:
            rows = layout_rows(params, v_m)
            if params.get("span") == "mirrored":
                # two layered panels share one span: each counts half of it
                lo, hi = torso_row_span(pattern, panel, rows)
                lo, hi = 0.5 * lo, 0.5 * hi
            else:
                lo, hi = row_extent(panel, rows)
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
    v_row = layout_rows(params, v)
    # a curved hem's lowest mesh points can sit a hair below the sampled outline: read their row just inside
    outline_v = panel.outline()[:, 1]
    lo, hi = torso_row_span(pattern, panel, np.clip(v_row, outline_v.min() + 1e-6, outline_v.max() - 1e-6))
    u_eff, lo_eff, hi_eff = folded_width(panel, u), folded_width(panel, lo), folded_width(panel, hi)
    fraction = (u_eff - lo_eff) / np.maximum(hi_eff - lo_eff, 1e-9)
    out = np.zeros((len(uv_m), 3))
    out[:, 1] = v
    rows = np.unique(np.round(v_row, 4))
    girth = dict(zip(rows, _torso_girth(pattern, ring, rows)))
    full = _FullRows(panel, girth) if ("gather" in params or "cone" in params) else None
    for y in rows:
        sel = np.abs(np.round(v_row, 4) - y) < 1e-9
        y_world, target = full.row(float(y)) if full else (float(y), girth[y])
        ellipse = body_ellipse(body, y_world, max_abs_x)
        if target > ellipse.perimeter():
            ellipse = ellipse.scaled_to(target)
        xz, normal = ellipse.points_between(theta0, theta1, fraction[sel])
        # an outer layer (a wrap's overlap) starts its standoff outside the panels it lies over
        offset = fold_offset_m(panel, u[sel]) + params.get("standoff_m", 0.0)
        if full:
            offset = offset + full.waves(ellipse, theta0, theta1, hi_eff[sel][0] - lo_eff[sel][0], fraction[sel])
            out[sel, 1] = y_world
        side = fold_side_offset_m(panel, u[sel])  # along the row: the normal turned a quarter in XZ
        out[sel, 0] = xz[:, 0] + offset * normal[:, 0] - side * normal[:, 1]
        out[sel, 2] = xz[:, 1] + offset * normal[:, 1] + side * normal[:, 0]
    above = v > top
    if np.any(above):
        out[above] = _draw_in(body, out[above])
    return out


class _FullRows:
    """Rows of a panel with more fabric than its ring: gathered (``gather``: the top ``ratio`` x its seam's
    girth, easing to its own width at the bottom) or hung as a cone (``cone``: a circle skirt's gores, the rows
    raised so the cone's slant keeps the fabric's length, the girth grown at the cone's angle). The fabric a row
    has beyond its arc is laid as radial zig-zag folds, ``wave_m`` of fabric each (the cloth then gathers or
    hangs in godets from there)."""

    def __init__(self, panel: PatternPanel, girth: dict) -> None:
        params = panel.placement.params
        self.gather = params.get("gather")
        self.cone = params.get("cone")
        self.v_top = float(panel.corners_m[:, 1].max())
        self.v_bot = float(panel.corners_m[:, 1].min())
        self.girth = girth
        self.top_girth = girth[max(girth)]
        self.wave_m = (self.gather or self.cone)["wave_m"]

    def row(self, v: float) -> tuple[float, float]:
        """World height and the girth to lay the row on."""
        if self.cone:
            phi = np.radians(self.cone["deg"])
            drop = self.v_top - v
            return self.v_top - drop * float(np.cos(phi)), min(self.girth[v], self.top_girth + 2 * np.pi * drop * float(np.sin(phi)))
        t = np.clip((v - self.v_bot) / max(self.v_top - self.v_bot, 1e-9), 0.0, 1.0)
        return v, self.girth[v] / (1.0 + (self.gather["ratio"] - 1.0) * float(t))

    def waves(self, ellipse: "Ellipse", theta0: float, theta1: float, width_m: float, fraction: np.ndarray) -> np.ndarray:
        arc_m = ellipse.perimeter() * abs(theta1 - theta0) / (2 * np.pi)
        excess = max(width_m / max(arc_m, 1e-9), 1.0)
        n = max(1, int(round(width_m / self.wave_m)))
        depth = 0.5 * arc_m / n * float(np.sqrt(excess**2 - 1.0))
        x = fraction * n
        return depth * (1.0 - np.abs(2.0 * (x - np.floor(x)) - 1.0))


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
    out = centre + radius[:, None] * (np.cos(angle)[:, None] * e0[None] + np.sin(angle)[:, None] * e1[None])
    if params.get("past_joint") == "neck":
        past = v > params["axis_v_m"]
        out[past] = _past_joint_to_neck(panel, body, start, ref, params, v[past], radius[past], angle[past],
                                        bool(params.get("flip", False)))
    return out


RAGLAN_NECK_REACH_M = 0.065
"""A raglan sleeve's top row is laid round a point this far out from the neck's axis (beside the neck)."""


def _past_joint_to_neck(panel: PatternPanel, body, joint: np.ndarray, ref: np.ndarray, params: dict, v: np.ndarray,
                        radius: np.ndarray, angle: np.ndarray, flip: bool) -> np.ndarray:
    """A raglan sleeve's rows above the shoulder joint: their centres run from the joint in along the shoulder to
    beside the neck (reached by the panel's top row), each row an arc over the top as the cap's rows are, so the
    sleeve's top lies over the shoulder and its top edge on the neckline."""
    neck = np.array(body.landmarks["neck_base"], dtype=np.float64)
    target = neck + np.array([np.sign(joint[0]) * RAGLAN_NECK_REACH_M, 0.0, 0.0])
    along = target - joint
    d = along / np.linalg.norm(along)
    e0 = ref - (ref @ d) * d
    e0 /= np.linalg.norm(e0)
    e1 = np.cross(d, e0)
    if flip:
        e1 = -e1
    top = float(panel.corners_m[:, 1].max())
    t = np.clip((v - params["axis_v_m"]) / max(top - params["axis_v_m"], 1e-9), 0.0, 1.0)
    centre = joint[None] + t[:, None] * along[None]
    return centre + radius[:, None] * (np.cos(angle)[:, None] * e0[None] + np.sin(angle)[:, None] * e1[None])


def place_panels(pattern: Pattern, meshes: Sequence, body) -> list[np.ndarray]:
    """3D start positions of every panel's mesh vertices, outside the body by the clearance."""
    from pipeline.template.fitting import push_outside

    from pipeline.pattern.attach import ATTACHED, place_attached

    placed: list[np.ndarray | None] = []
    for panel, mesh in zip(pattern.panels, meshes):
        kind = panel.placement.kind
        if kind == "on":
            placed.append(None)  # after its host
            continue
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
        placed.append(_loosen(mesh, push_outside(body, xyz, CLEARANCE_M)))
    # collars, cuffs and hoods start from where the edges they are sewn to were laid (in pattern order: a cuff on
    # a sleeve, a hood on the neckline)
    for i, (panel, mesh) in enumerate(zip(pattern.panels, meshes)):
        if placed[i] is None and panel.placement.kind in ATTACHED:
            placed[i] = push_outside(body, place_attached(pattern, i, meshes, placed, body), CLEARANCE_M)
    for i, (panel, mesh) in enumerate(zip(pattern.panels, meshes)):
        if panel.placement.kind == "on":
            host = pattern.panel_index(panel.placement.params["host"])
            placed[i] = place_on_host(panel, mesh, meshes[host], placed[host], body, pattern.panels[host])
    return placed


LOOSE_INSET_M = 0.006
"""The host's fabric cut loose under a pocket starts with its free edge this far inside the seam (towards the
pocket's middle), so the two layers do not start on one line."""


def _loosen(mesh, xyz: np.ndarray) -> np.ndarray:
    for copies in getattr(mesh, "loose_vertices", {}).values():
        if len(copies) == 0:
            continue
        # towards the middle of the faces cut loose (below a flap's line, inside a pocket's chain)
        loose_faces = mesh.faces[np.isin(mesh.faces, copies).any(axis=1)]
        centre = xyz[np.setdiff1d(loose_faces.ravel(), copies)].mean(axis=0)
        towards = centre - xyz[copies]
        xyz[copies] += LOOSE_INSET_M * towards / np.maximum(np.linalg.norm(towards, axis=1, keepdims=True), 1e-9)
    return xyz


SEWN_ON_STANDOFF_M = 0.004
"""How far a sewn-on panel (pocket, flap) starts off its host's surface: about a fabric layer and the cloth's
contact radius, so it starts as a second layer."""


def place_on_host(panel: PatternPanel, mesh, host_mesh, host_xyz: np.ndarray, body,
                  host: PatternPanel) -> np.ndarray:
    """A panel drawn in its host's pattern space (a pocket), lifted through the host's own placement: each vertex
    lands where the host's point of the same pattern coordinates went, pushed off the host's surface by
    ``layer`` x the standoff away from the body, less near its sewn edges (they lie on the host's line). A panel
    cut shorter than the stretch of host it covers (a belt: pipeline.pattern.library.belt) names ``u_map``, its own
    U knots and the host's they land on, and starts stretched over it. A point over a notch in the ``host``'s
    outline (a belt over a dart's wedge) lands between the notch's two sides on its row, by its fraction across."""
    uv = mesh.uv_m
    on_host = on_host_uv(panel, uv)
    face, bary = locate_in_mesh(host_mesh.uv_m, host_mesh.faces, on_host)
    tri = host_xyz[host_mesh.faces[face]]
    xyz = np.einsum("nk,nkd->nd", bary, tri)
    _bridge_notches(host, host_mesh, host_xyz, on_host, xyz)
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-12)
    query = body.distance_query()
    outward = query.signed_distance(xyz + 0.005 * normal) >= query.signed_distance(xyz - 0.005 * normal)
    normal[~outward] *= -1.0
    open_edges = set(panel.placement.params.get("open_edges", ()))
    sewn = [i for i in range(len(panel.edges)) if i not in open_edges]
    edge_len = float(np.median(np.linalg.norm(np.diff(uv[mesh.edge_vertices[sewn[0]]], axis=0), axis=1))) if sewn else 0.02
    dist = np.full(len(uv), np.inf)
    for i in sewn:
        dist = np.minimum(dist, _segment_distance(uv, panel.edge_polyline(i, 2)))
    lift = panel.placement.params.get("layer", 1.0) * SEWN_ON_STANDOFF_M * np.clip(dist / edge_len, 0.0, 1.0)
    return xyz + lift[:, None] * normal


def _bridge_notches(host: PatternPanel, host_mesh, host_xyz: np.ndarray, points_uv: np.ndarray,
                    xyz: np.ndarray) -> None:
    """Points outside the host's outline but between two of its crossings on their row: the nearest face would put
    every one of them on the notch's nearer side, several on one point (a triangle with no area, which the cloth
    engine drops while counting its bending edges without it); instead each lands on the straight line between
    the two sides' placed points, at its fraction across."""
    from pipeline.pattern.mesh import points_in_polygon

    outline = host.outline()
    outside = np.flatnonzero(~points_in_polygon(points_uv, outline))
    if len(outside) == 0:
        return
    a, b = outline, np.roll(outline, -1, axis=0)
    bridged, sides = [], []
    for i in outside:
        u, v = points_uv[i]
        crossing = (a[:, 1] - v) * (b[:, 1] - v) < 0
        t = (v - a[crossing, 1]) / (b[crossing, 1] - a[crossing, 1])
        us = a[crossing, 0] + t * (b[crossing, 0] - a[crossing, 0])
        left, right = us[us < u], us[us > u]
        if len(left) and len(right):  # else beyond the panel's side: the nearest face holds it
            bridged.append(i)
            sides += [(left.max(), v), (right.min(), v)]
    if not bridged:
        return
    sides_uv = np.array(sides)
    face, bary = locate_in_mesh(host_mesh.uv_m, host_mesh.faces, sides_uv)
    ends = np.einsum("nk,nkd->nd", bary, host_xyz[host_mesh.faces[face]]).reshape(-1, 2, 3)
    lo_u, hi_u = sides_uv[0::2, 0], sides_uv[1::2, 0]
    s = ((points_uv[bridged, 0] - lo_u) / (hi_u - lo_u))[:, None]
    xyz[bridged] = (1.0 - s) * ends[:, 0] + s * ends[:, 1]


def on_host_uv(panel: PatternPanel, uv_m: np.ndarray) -> np.ndarray:
    """[n, 2] the host's pattern coordinates a sewn-on panel's points ``uv_m`` are placed at: the same, or U through
    the panel's ``u_map`` (piecewise linear, its own knots to the host's)."""
    u_map = panel.placement.params.get("u_map")
    if u_map is None:
        return uv_m
    own, host = (np.asarray(k, dtype=np.float64) for k in u_map)
    return np.stack([np.interp(uv_m[:, 0], own, host), uv_m[:, 1]], 1)


def _segment_distance(points: np.ndarray, segment: np.ndarray) -> np.ndarray:
    a, b = segment[0], segment[-1]
    d = b - a
    t = np.clip(((points - a) @ d) / max(float(d @ d), 1e-12), 0.0, 1.0)
    return np.linalg.norm(points - (a + t[:, None] * d), axis=1)


def locate_in_mesh(uv: np.ndarray, faces: np.ndarray, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The face of a 2D mesh holding each point and the point's barycentric coordinates there (the nearest face,
    clamped, for a point just outside)."""
    a, b, c = uv[faces[:, 0]], uv[faces[:, 1]], uv[faces[:, 2]]
    v0, v1 = b - a, c - a
    den = v0[:, 0] * v1[:, 1] - v1[:, 0] * v0[:, 1]
    p = points[:, None, :] - a[None]
    l1 = (p[..., 0] * v1[None, :, 1] - v1[None, :, 0] * p[..., 1]) / den[None]
    l2 = (v0[None, :, 0] * p[..., 1] - p[..., 0] * v0[None, :, 1]) / den[None]
    l0 = 1.0 - l1 - l2
    worst = np.minimum(np.minimum(l0, l1), l2)
    face = np.argmax(worst, axis=1)
    bary = np.stack([l0[np.arange(len(points)), face], l1[np.arange(len(points)), face],
                     l2[np.arange(len(points)), face]], 1)
    bary = np.clip(bary, 0.0, None)
    return face, bary / bary.sum(axis=1, keepdims=True)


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
