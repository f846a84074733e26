"""Laying the panels that are turned back over the panel they are sewn to: lapels over the fronts, a fall collar
down over the shoulders, back and upper chest.

Laid flat out from its seam, such a panel would stand off the body and only gravity could fold it, which the
cloth does not do over a steep seam (a lapel's roll line is nearly vertical). So each starts turned back: from its
seam it rises ``TURN_LIFT_M`` off the panel it is sewn to, then lies over it at that height, its pattern distance
from the seam laid along the host's surface away from the seam. The seam itself starts closed.

A lapel is drawn in its front's pattern space (the front's own extension past the roll line): each point is
reflected across the roll line into the front and lifted through the front's placed mesh, so the lapel follows
the chest's curve. A collar's seam runs over several panels (the fronts' and the back's necklines), so it is laid
along directions read off the placed panels at its seam instead.
"""

from __future__ import annotations

import numpy as np

from pipeline.pattern.attach import join_partners
from pipeline.pattern.model import Pattern

TURN_LIFT_M = 0.008
"""A turned-back panel starts this far off the panel it lies over (a cloth layer and the engine's contact
thickness, with room: the fold at the seam is where the two layers are closest)."""
FRAME_SMOOTH = 5
"""Seam samples each side averaged into a collar's laying directions (the neckline turns a corner at the side
neck point, where a fall collar fans out over the shoulder)."""


def outward_normals(body, points: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """``normals`` (unit) flipped where they point into the body."""
    query = body.distance_query()
    ahead = query.signed_distance(points + 0.003 * normals)
    behind = query.signed_distance(points - 0.003 * normals)
    return np.where((ahead >= behind)[:, None], normals, -normals)


def _join_line(panel) -> tuple[np.ndarray, np.ndarray]:
    """Start and end corner of the panel's straight ``join`` edge."""
    e = panel.edges[[x.label for x in panel.edges].index("join")]
    return panel.corners_m[e.start], panel.corners_m[e.end]


def place_lapel(pattern: Pattern, index: int, meshes, placed, body) -> np.ndarray:
    """3D start positions of a lapel's vertices: reflected across its ``join`` edge (the roll line) into its host
    front's pattern space, less the lift, lifted through the host's placement and raised ``TURN_LIFT_M`` (less
    within that distance of the roll line, so the seam starts closed)."""
    from pipeline.geometry.normals import vertex_normals
    from pipeline.pattern.place import locate_in_mesh

    panel, mesh = pattern.panels[index], meshes[index]
    host = pattern.panel_index(panel.placement.params["host"])
    if placed[host] is None:
        raise ValueError(f"panel {panel.name}: its host {pattern.panels[host].name} is not placed yet")
    start, end = _join_line(panel)
    along = (end - start) / np.linalg.norm(end - start)
    across = np.array([-along[1], along[0]])
    rel = mesh.uv_m - start
    s, d = rel @ along, rel @ across
    if np.median(d) < 0:
        across, d = -across, -d  # ``across`` points into the lapel
    d = np.maximum(d, 0.0)
    lift = np.minimum(d, TURN_LIFT_M)
    folded = start + s[:, None] * along - (d - lift)[:, None] * across
    host_mesh, host_xyz = meshes[host], placed[host]
    face, bary = locate_in_mesh(host_mesh.uv_m, host_mesh.faces, folded)
    corners = host_mesh.faces[face]
    xyz = np.einsum("nk,nkd->nd", bary, host_xyz[corners])
    n = np.einsum("nk,nkd->nd", bary, vertex_normals(host_xyz, host_mesh.faces)[corners])
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
    n = outward_normals(body, xyz, n)
    return xyz + lift[:, None] * n


def seam_frames(pattern: Pattern, index: int, meshes, placed, body) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """For each base vertex of panel ``index`` (its ``join`` edges' partners): (pattern UV on this panel, placed 3D
    point, unit direction along the partner's surface away from the seam, unit outward normal there)."""
    from pipeline.geometry.normals import vertex_normals

    uv, xyz, away, normal = [], [], [], []
    for a, j, b in join_partners(pattern, index, meshes, placed, with_lines=False):
        uv.append(meshes[index].uv_m[a])
        xyz.append(placed[j][b])
        away.append(_into_panel(meshes[j].faces, placed[j], b))
        normal.append(outward_normals(body, placed[j][b], vertex_normals(placed[j], meshes[j].faces)[b]))
    if not uv:
        raise ValueError(f"panel {pattern.panels[index].name}: no placed partner for its base edges")
    return np.concatenate(uv), np.concatenate(xyz), np.concatenate(away), np.concatenate(normal)


def _into_panel(faces: np.ndarray, xyz: np.ndarray, seam: np.ndarray) -> np.ndarray:
    """[len(seam), 3] mean direction from each seam vertex to its mesh neighbours off the seam."""
    on_seam = np.zeros(len(xyz), dtype=bool)
    on_seam[seam] = True
    total = np.zeros((len(xyz), 3))
    count = np.zeros(len(xyz))
    for k in range(3):
        a, b = faces[:, k], faces[:, (k + 1) % 3]
        for p, q in ((a, b), (b, a)):
            keep = on_seam[p] & ~on_seam[q]
            np.add.at(total, p[keep], xyz[q[keep]] - xyz[p[keep]])
            np.add.at(count, p[keep], 1.0)
    out = total[seam]
    # a seam vertex whose every neighbour is on the seam (a corner's) takes its seam neighbours' direction below
    return np.where((count[seam] > 0)[:, None], out / np.maximum(count[seam], 1.0)[:, None], np.nan)


def fall_directions(fraction: np.ndarray, base_fraction: np.ndarray, base_xyz: np.ndarray, base_away: np.ndarray,
                    base_normal: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(point on the seam, direction away from it along the surface, outward normal, the seam's direction) at each
    ``fraction`` along a collar's seam, from its base samples (``base_fraction`` of each): directions smoothed over
    ``FRAME_SMOOTH`` samples each side and made square to the seam and to the normal."""
    order = np.argsort(base_fraction, kind="stable")
    f, xyz, away, normal = base_fraction[order], base_xyz[order], base_away[order], base_normal[order]
    keep = np.concatenate([[True], np.diff(f) > 1e-9])
    f, xyz = f[keep], xyz[keep]
    away, normal = _merged(keep, away), _merged(keep, normal)
    away, normal = _smoothed(away), _smoothed(normal)
    tangent = np.gradient(xyz, axis=0)
    tangent /= np.maximum(np.linalg.norm(tangent, axis=1, keepdims=True), 1e-12)
    normal -= (normal * tangent).sum(1, keepdims=True) * tangent
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-12)
    side = np.cross(normal, tangent)
    side *= np.sign((side * away).sum(1, keepdims=True) + 1e-12)
    at = lambda values: np.stack([np.interp(fraction, f, values[:, k]) for k in range(3)], 1)
    unit = lambda v: v / np.maximum(np.linalg.norm(v, axis=1, keepdims=True), 1e-12)
    return at(xyz), unit(at(side)), unit(at(normal)), unit(at(tangent))


def _merged(keep: np.ndarray, values: np.ndarray) -> np.ndarray:
    """``values`` (sorted by fraction) with the samples that share a fraction (a corner sewn on two edges)
    averaged into the one ``keep`` marks, NaNs (corner vertices with no inner neighbour) left out of the average."""
    groups = np.cumsum(keep) - 1
    total = np.zeros((int(groups[-1]) + 1, 3))
    count = np.zeros(len(total))
    ok = np.isfinite(values).all(axis=1)
    np.add.at(total, groups[ok], values[ok])
    np.add.at(count, groups[ok], 1.0)
    out = total / np.maximum(count, 1.0)[:, None]
    # a corner sample with no finite value takes its nearest neighbour's
    for i in np.flatnonzero(count == 0):
        near = np.flatnonzero(count > 0)
        out[i] = out[near[np.argmin(np.abs(near - i))]]
    return out


def _smoothed(values: np.ndarray) -> np.ndarray:
    """A moving average over ``FRAME_SMOOTH`` samples each side (clamped at the ends), renormalised."""
    n = len(values)
    idx = np.clip(np.arange(n)[:, None] + np.arange(-FRAME_SMOOTH, FRAME_SMOOTH + 1)[None], 0, n - 1)
    out = values[idx].mean(axis=1)
    return out / np.maximum(np.linalg.norm(out, axis=1, keepdims=True), 1e-12)


def seam_polyline(panel) -> np.ndarray:
    """[m, 2] the panel's seam in its pattern space: its ``join_<k>`` edges one after another (k = 0, 1, ...)."""
    joins = sorted((int(e.label.split("_")[1]), i) for i, e in enumerate(panel.edges) if e.label.startswith("join_"))
    parts = [panel.edge_polyline(i, 64 if panel.edges[i].control_m else 2) for _, i in joins]
    return np.concatenate([parts[0]] + [q[1:] for q in parts[1:]])


def along_polyline(points: np.ndarray, line: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(arc length along ``line`` of each point's nearest point on it, the distance to it, the angle (radians) from
    the line's left normal there to the point, towards the line's direction: 0 straight out from a smooth stretch,
    up to half the turn either side round a corner of the line, whose normal is its two segments' mean)."""
    a, b = line[:-1], line[1:]
    seg = b - a
    length = np.linalg.norm(seg, axis=1)
    start = np.concatenate([[0.0], np.cumsum(length)])[:-1]
    t = np.clip(((points[:, None] - a[None]) * seg[None]).sum(2) / np.maximum(length**2, 1e-18)[None], 0.0, 1.0)
    gap = np.linalg.norm(points[:, None] - (a[None] + t[..., None] * seg[None]), axis=2)
    k = np.argmin(gap, axis=1)
    rows = np.arange(len(points))
    along = seg / np.maximum(length, 1e-18)[:, None]
    left = np.stack([-along[:, 1], along[:, 0]], 1)
    corner = np.concatenate([left[:1], left[:-1] + left[1:], left[-1:]])
    corner /= np.maximum(np.linalg.norm(corner, axis=1, keepdims=True), 1e-12)
    tk = t[rows, k][:, None]
    normal = (1.0 - tk) * corner[k] + tk * corner[k + 1]
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-12)
    forward = np.stack([normal[:, 1], -normal[:, 0]], 1)
    out = points - (a[k] + tk * seg[k])
    angle = np.arctan2((out * forward).sum(1), (out * normal).sum(1))
    return start[k] + t[rows, k] * length[k], gap[rows, k], np.where(gap[rows, k] > 1e-9, angle, 0.0)


def place_fall_collar(pattern: Pattern, index: int, meshes, placed, body) -> np.ndarray:
    """3D start positions of a fall collar's vertices: each at its pattern distance from the seam, turned down
    over the panels the seam is sewn to (read off them at its place along the seam)."""
    panel, mesh = pattern.panels[index], meshes[index]
    line = seam_polyline(panel)
    total = float(np.linalg.norm(np.diff(line, axis=0), axis=1).sum())
    s, d, fan = along_polyline(mesh.uv_m, line)
    uv, xyz, away, normal = seam_frames(pattern, index, meshes, placed, body)
    base_s = along_polyline(uv, line)[0]
    on_seam, along, out, forward = fall_directions(s / total, base_s / total, xyz, away, normal)
    # round a corner of the seam (a fall collar's at each side neck point) the cloth fans out over the shoulder:
    # each point leaves the corner at its own angle, as in the pattern
    direction = np.cos(fan)[:, None] * along + np.sin(fan)[:, None] * forward
    direction -= (direction * out).sum(1, keepdims=True) * out
    direction /= np.maximum(np.linalg.norm(direction, axis=1, keepdims=True), 1e-12)
    return place_fall(on_seam, direction, out, d)


def place_fall(on_seam: np.ndarray, away: np.ndarray, normal: np.ndarray, distance_m: np.ndarray) -> np.ndarray:
    """Points ``distance_m`` (pattern distance from the seam) along the turned-down collar: up off the bodice by
    ``TURN_LIFT_M``, then along it."""
    d = distance_m[:, None]
    lift = np.minimum(d, TURN_LIFT_M)
    return on_seam + lift * normal + (d - lift) * away
