"""Placing the panels that hang off other panels (a collar off the neckline, a cuff off a sleeve, a hood off the
neckline and round the head): each is laid from where the edges it is sewn to were placed, so its seam starts
closed and only its free part has to find its shape.

Such a panel names its base edges ``join...``; its base is the straight row ``base_v_m`` of its pattern. Every
row of the panel is mapped onto the base curve by its fraction along the row, then moved off it along a
direction the placement names, by its pattern distance from the base.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from pipeline.pattern.model import Pattern

ATTACHED = ("collar", "cuff", "hood", "strap", "halter", "lapel", "fall")
"""Placement kinds laid from their partners (pipeline.pattern.place places them after every other panel)."""

HOOD_EASE_M = 0.03
"""Room between the head and the hood as it is laid (the hood's own cut has more)."""
HOOD_BASE_BLEND_M = 0.1
"""Over this much pattern height above the neckline a hood blends from the neckline to its shell round the head."""
HOOD_SEAM_SPREAD = 0.5
"""A hood vertex stands at least this fraction of its pattern distance from the centre seam off the mid-plane, so
the two halves never start on top of each other."""


def join_partners(pattern: Pattern, index: int, meshes, placed,
                  with_lines: bool = True) -> Iterator[tuple[np.ndarray, int, np.ndarray]]:
    """For each stitch that sews one of panel ``index``'s ``join`` edges to another panel already placed: (this
    panel's vertices along the edge, the partner panel's index, the partner's vertices paired with them in order).
    ``with_lines=False`` skips stitches onto or from a line inside a panel (a pocket's placement line)."""
    panel = pattern.panels[index]
    for s in pattern.stitches:
        for mine, other in ((s.a, s.b), (s.b, s.a)):
            if mine.panel != panel.name or other.panel == panel.name:
                continue
            if not with_lines and (mine.line or other.line):
                continue
            if not panel.edges[mine.edge].label.startswith("join"):
                continue
            j = pattern.panel_index(other.panel)
            if placed[j] is None:
                continue
            b = meshes[j].edge_vertices[other.edge]
            # a stitch pairs a[k] with b reversed (the face-to-face convention); the pairing is symmetric
            yield meshes[index].edge_vertices[mine.edge], j, (b[::-1] if s.reverse else b)


def base_pairs(pattern: Pattern, index: int, meshes, placed) -> tuple[np.ndarray, np.ndarray]:
    """Pattern UV of this panel's base vertices and the placed 3D points of the vertices they are sewn to."""
    uv, xyz = [], []
    for a, j, b in join_partners(pattern, index, meshes, placed):
        uv.append(meshes[index].uv_m[a])
        xyz.append(placed[j][b])
    if not uv:
        raise ValueError(f"panel {pattern.panels[index].name}: no placed partner for its base edges")
    return np.concatenate(uv), np.concatenate(xyz)


def _base_curve(base_uv: np.ndarray, base_xyz: np.ndarray):
    """The base as a function of pattern U (points sorted along U, duplicates at shared corners dropped)."""
    order = np.argsort(base_uv[:, 0], kind="stable")
    u, xyz = base_uv[order, 0], base_xyz[order]
    keep = np.concatenate([[True], np.diff(u) > 1e-9])
    u, xyz = u[keep], xyz[keep]
    return lambda q: np.stack([np.interp(q, u, xyz[:, k]) for k in range(3)], 1), (float(u[0]), float(u[-1]))


def place_attached(pattern: Pattern, index: int, meshes, placed, body) -> np.ndarray:
    """3D start positions of panel ``index``'s mesh vertices (before they are pushed off the body)."""
    from pipeline.pattern.place import row_extent

    panel, mesh = pattern.panels[index], meshes[index]
    params = panel.placement.params
    if panel.placement.kind in ("lapel", "fall"):
        from pipeline.pattern.turn import place_fall_collar, place_lapel

        place = place_lapel if panel.placement.kind == "lapel" else place_fall_collar
        return place(pattern, index, meshes, placed, body)
    base_uv, base_xyz = base_pairs(pattern, index, meshes, placed)
    curve, (u_lo, u_hi) = _base_curve(base_uv, base_xyz)
    u, v = mesh.uv_m[:, 0], mesh.uv_m[:, 1]
    base_v = float(params["base_v_m"])
    if "polar" in params:
        # a ring-sector collar: the seam is the inner arc (radius r, from angle a0 down to a1), so a point's
        # place along the seam is its angle and its distance off the seam its radius past r
        r, a0, a1 = params["polar"]
        angle = np.arctan2(v, u)
        angle = np.where(angle < a1 - 1e-6, angle + 2 * np.pi, angle)
        fraction = np.clip((a0 - angle) / (a0 - a1), 0.0, 1.0)
        base_angle = np.arctan2(base_uv[:, 1], base_uv[:, 0])
        base_angle = np.where(base_angle < a1 - 1e-6, base_angle + 2 * np.pi, base_angle)
        curve, _ = _base_curve(np.stack([(a0 - base_angle) / (a0 - a1), base_uv[:, 1]], 1), base_xyz)
        on_base = curve(fraction)
        distance = np.maximum(np.hypot(u, v) - r, 0.0)[:, None]
        return on_base + distance * collar_direction(body, on_base, params)
    lo, hi = row_extent(panel, v)
    fraction = np.clip((u - lo) / np.maximum(hi - lo, 1e-9), 0.0, 1.0)
    on_base = curve(u_lo + fraction * (u_hi - u_lo))
    if panel.placement.kind == "hood":
        return _hood(panel, mesh.uv_m, on_base, base_v, body, params)
    if panel.placement.kind == "strap":
        return _strap(panel, mesh.uv_m, base_uv, base_xyz, body)
    if panel.placement.kind == "halter":
        from pipeline.pattern.library.halter import place_halter_strap

        return place_halter_strap(panel, mesh.uv_m, base_uv, base_xyz, body)
    distance = np.abs(v - base_v)[:, None]
    if panel.placement.kind == "cuff":
        from pipeline.pattern.place import limb_axis

        _, d = limb_axis(body, params["limb"])
        return on_base + distance * d[None]
    return on_base + distance * collar_direction(body, on_base, params)


def collar_direction(body, on_base: np.ndarray, params: dict) -> np.ndarray:
    """Unit directions off the neckline: ``rise`` x up + ``spread`` x away from the neck's axis, with
    ``front_spread`` more spread where the neckline faces forward (under the chin a collar must lean out)."""
    axis = body.landmarks["neck_base"]
    out = on_base - axis[None]
    out[:, 1] = 0.0
    out /= np.maximum(np.linalg.norm(out, axis=1, keepdims=True), 1e-9)
    spread = params.get("spread", 0.0) + params.get("front_spread", 0.0) * np.clip(out[:, 2], 0.0, None) ** 2
    direction = params.get("rise", 1.0) * np.array([0.0, 1.0, 0.0])[None] + spread[:, None] * out
    return direction / np.linalg.norm(direction, axis=1, keepdims=True)


def head_ellipsoid(body) -> tuple[np.ndarray, np.ndarray]:
    """Centre and radii of the box round the head (above the top of the neck), grown by the hood's ease."""
    v = body.vertices
    head = v[v[:, 1] > body.landmarks["neck_top"][1]]
    lo, hi = head.min(axis=0), head.max(axis=0)
    return 0.5 * (lo + hi), 0.5 * (hi - lo) + HOOD_EASE_M


def _hood(panel, uv_m: np.ndarray, on_base: np.ndarray, base_v: float, body, params: dict) -> np.ndarray:
    """A hood half laid over its side of the head: the pattern (front edge at U = 0, |U| growing to the back)
    stretched over the head's side view, each point pushed out sideways to the head's ellipsoid; near the
    neckline it blends into the neckline it is sewn to."""
    centre, radii = head_ellipsoid(body)
    side = float(params["side"])
    u, v = np.abs(uv_m[:, 0]), uv_m[:, 1] - base_v
    outline = panel.outline()
    depth, height = float(np.abs(outline[:, 0]).max()), float(outline[:, 1].max() - base_v)
    z_front = centre[2] + 0.6 * radii[2]
    z = z_front - u / depth * (z_front - (centre[2] - radii[2]))
    y_base = float(on_base[:, 1].min())
    y = y_base + v / height * (centre[1] + radii[1] - y_base)
    q = 1.0 - ((y - centre[1]) / radii[1]) ** 2 - ((z - centre[2]) / radii[2]) ** 2
    seam = panel.edge_polyline([e.label for e in panel.edges].index("seam"), 64)
    to_seam = np.min(np.linalg.norm(uv_m[:, None, :] - seam[None], axis=2), axis=1)
    x = side * np.maximum(radii[0] * np.sqrt(np.clip(q, 0.0, None)), HOOD_SEAM_SPREAD * to_seam)
    shell = np.stack([centre[0] + x, y, z], 1)
    # low down the hood rises off the neckline like a stand collar (clear of the bodice below it), then
    # blends into the shell
    stand = on_base + v[:, None] * collar_direction(body, on_base, {"rise": 1.0, "spread": 0.3, "front_spread": 0.6})
    w = np.clip(1.0 - v / HOOD_BASE_BLEND_M, 0.0, 1.0)[:, None]
    return w * stand + (1.0 - w) * shell


def _strap(panel, uv_m: np.ndarray, base_uv: np.ndarray, base_xyz: np.ndarray, body) -> np.ndarray:
    """A strap laid from the front's strap base (its V = 0 end) up over the shoulder to the back's (its top
    end): its centre line a curve through both ends' middles and a point over the shoulder between them, its
    width along each end's own line, blended along the strap."""
    from pipeline.pattern.fit import shoulder_top_profile
    from pipeline.pattern.place import CLEARANCE_M

    length = float(panel.corners_m[:, 1].max())
    ends = []
    for at_front in (True, False):
        sel = base_uv[:, 1] < 0.5 * length if at_front else base_uv[:, 1] >= 0.5 * length
        u, xyz = base_uv[sel, 0], base_xyz[sel]
        # the end's line fitted through its partners: xyz = at_zero + u * slope (U = 0 is the strap's middle)
        centre, du = xyz.mean(axis=0), u - u.mean()
        slope = (du[:, None] * (xyz - centre)).sum(axis=0) / max(float(du @ du), 1e-12)
        ends.append((centre - u.mean() * slope, slope))
    (p0, across0), (p1, across1) = ends
    x = 0.5 * (p0[0] + p1[0])
    top = np.array([x, shoulder_top_profile(body, np.array([abs(x)]))[0] + CLEARANCE_M, body.landmarks["neck_base"][2]])
    control = 2.0 * top - 0.5 * (p0 + p1)  # the quadratic through ``top`` at its middle
    t = np.linspace(0.0, 1.0, 201)[:, None]
    curve = (1 - t) ** 2 * p0 + 2 * (1 - t) * t * control + t**2 * p1
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(curve, axis=0), axis=1))])
    along = np.clip(uv_m[:, 1] / length, 0.0, 1.0) * s[-1]
    point = np.stack([np.interp(along, s, curve[:, k]) for k in range(3)], 1)
    w = (along / s[-1])[:, None]
    across = (1.0 - w) * across0[None] + w * across1[None]
    return point + uv_m[:, :1] * across
