"""Panels to triangles: every edge sampled at the target edge length (a stitched pair of edges gets the same
count on both sides, so the stitch pairs vertices one to one), the inside meshed by Shewchuk's Triangle with no
extra points on the outline or on fold lines."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pipeline.pattern.model import EdgeRef, Pattern, PatternPanel

MIN_ANGLE_DEG = 28.0
"""Triangle's quality bound; the sewn garment must keep >= 20 deg after the cloth has moved it."""
BUTTON_RIM_POINTS = 6
RIM_ANGLES = np.linspace(0.0, 2.0 * np.pi, BUTTON_RIM_POINTS, endpoint=False)
BUTTON_FOOT = 1.8
"""The ring of cloth vertices round a button, at this many button radii."""


@dataclass(frozen=True)
class PanelMesh:
    uv_m: np.ndarray
    """[n, 2] vertices in pattern space."""
    faces: np.ndarray
    """[t, 3] counter-clockwise in pattern space (clockwise on a panel placed ``inside_out``)."""
    edge_vertices: tuple[np.ndarray, ...]
    """Per outline edge, its vertex indices from the edge's start corner to its end corner."""
    line_vertices: dict[str, np.ndarray] = field(default_factory=dict)
    """Per interior stitch line (SewnOnSite), its vertex indices from start to end (the outside faces' copies)."""
    loose_vertices: dict[str, np.ndarray] = field(default_factory=dict)
    """Per site, the copies of its line vertices that the faces cut loose under the sewn-on panel use."""
    button_vertices: tuple[np.ndarray, ...] = ()
    """Per button of the panel, its vertex indices: the centre, then the rim ring."""
    under_line_vertices: dict[str, np.ndarray] = field(default_factory=dict)
    """Per interior stitch line, its vertex indices on the loose side: the copies, and the chain's own ends where
    the line has one (where a sewn-on panel's lining is sewn, ``EdgeRef.under``)."""

    def ref_vertices(self, ref: EdgeRef) -> np.ndarray:
        if ref.line:
            return (self.under_line_vertices if ref.under else self.line_vertices)[ref.line]
        return self.edge_vertices[ref.edge]


def ref_key(ref: EdgeRef) -> tuple[str, int | str]:
    """The sample-count key of the edge or interior line a stitch end names."""
    return (ref.panel, ref.line) if ref.line else (ref.panel, ref.edge)


def edge_len_for_budget(pattern: Pattern, vertex_budget: int, fill: float = 0.85) -> float:
    """Edge length of an equilateral mesh over every panel's area with ``fill`` x ``vertex_budget`` vertices."""
    area_m2 = sum(abs(p.area_m2()) for p in pattern.panels)
    return float(np.sqrt(2.0 * area_m2 / (np.sqrt(3.0) * fill * vertex_budget)))


def edge_sample_counts(pattern: Pattern, edge_len_m: float) -> dict[tuple[str, int | str], int]:
    """Points per edge and per interior stitch line (ends included); both ends of a stitch get the larger of
    their two counts."""
    counts: dict[tuple[str, int | str], int] = {
        (p.name, i): max(2, int(round(p.edge_length_m(i) / (edge_len_m * p.mesh_scale))) + 1)
        for p in pattern.panels
        for i in range(len(p.edges))
    }
    for p in pattern.panels:
        for site in p.sites:
            for name, a, b in site.lines():
                counts[(p.name, name)] = max(2, int(round(float(np.linalg.norm(b - a)) / edge_len_m)) + 1)
    for s in pattern.stitches:
        ka, kb = ref_key(s.a), ref_key(s.b)
        counts[ka] = counts[kb] = max(counts[ka], counts[kb])
    return counts


def _fold_segments(panel: PatternPanel, outline: np.ndarray, edge_len_m: float) -> list[np.ndarray]:
    """Vertical fold lines clipped to the panel, as sampled polylines strictly inside it."""
    lines = []
    for fold in panel.folds:
        for u in (fold.u_from_m, fold.u_to_m):
            v_hits = vertical_hits(outline, u)
            if len(v_hits) < 2:
                continue
            lo, hi = min(v_hits), max(v_hits)
            n = max(2, int(round((hi - lo) / edge_len_m)) + 1)
            vs = np.linspace(lo, hi, n)[1:-1]
            if len(vs):
                lines.append(np.stack([np.full_like(vs, u), vs], 1))
    return lines


def vertical_hits(outline: np.ndarray, u: float) -> list[float]:
    """Pattern V of every point where the closed polyline ``outline`` crosses the vertical line at pattern U ``u``."""
    a, b = outline, np.roll(outline, -1, axis=0)
    hits = []
    for (u0, v0), (u1, v1) in zip(a, b):
        if (u0 - u) * (u1 - u) < 0:
            hits.append(v0 + (u - u0) / (u1 - u0) * (v1 - v0))
    return hits


def mesh_panel(panel: PatternPanel, counts: dict[tuple[str, int], int], edge_len_m: float) -> PanelMesh:
    """Triangulate one panel with the given per-edge sample counts."""
    import triangle

    boundary, edge_index = [], []
    for i in range(len(panel.edges)):
        pts = panel.edge_points(i, counts[(panel.name, i)])
        start = len(boundary)
        boundary.extend(pts[:-1])
        edge_index.append(np.arange(start, start + len(pts)))
    n_boundary = len(boundary)
    edge_vertices = tuple(np.where(idx == n_boundary, 0, idx) for idx in edge_index)
    outline = np.asarray(boundary)
    segments = [[k, (k + 1) % n_boundary] for k in range(n_boundary)]
    points = list(outline)
    for line in _fold_segments(panel, outline, edge_len_m):
        start = len(points)
        points.extend(line)
        segments.extend([[start + k, start + k + 1] for k in range(len(line) - 1)])
    line_vertices: dict[str, np.ndarray] = {}
    for site in panel.sites:
        # consecutive lines share their corner: one point each
        corner_index: dict[int, int] = {}
        for k in site.line_indices():
            name, a, b = site.line_name(k), site.corners_m[k], site.corners_m[k + 1]
            pts = np.linspace(a, b, counts[(panel.name, name)])
            idx = []
            for j, pt in enumerate(pts):
                corner = k if j == 0 else k + 1 if j == len(pts) - 1 else None
                if corner is not None and corner in corner_index:
                    idx.append(corner_index[corner])
                    continue
                idx.append(len(points))
                points.append(pt)
                if corner is not None:
                    corner_index[corner] = idx[-1]
            segments.extend([[idx[j], idx[j + 1]] for j in range(len(idx) - 1)])
            line_vertices[name] = np.asarray(idx)
    button_vertices = []
    for button in panel.buttons:
        # a centre and a rim of BUTTON_RIM_POINTS: the disc gets its own vertices whatever the edge length; a
        # ring further out (staggered) stays on the cloth, so the disc's raised edge slopes down over well-shaped
        # triangles instead of slivers
        ring = button.radius_m * np.stack([np.cos(RIM_ANGLES), np.sin(RIM_ANGLES)], 1)
        foot = BUTTON_FOOT * button.radius_m * np.stack([np.cos(RIM_ANGLES + np.pi / BUTTON_RIM_POINTS),
                                                         np.sin(RIM_ANGLES + np.pi / BUTTON_RIM_POINTS)], 1)
        button_vertices.append(np.arange(len(points), len(points) + 1 + len(ring)))
        points.extend(np.array([[button.u_m, button.v_m]]))
        points.extend(ring + [button.u_m, button.v_m])
        points.extend(foot + [button.u_m, button.v_m])
    max_area = 0.5 * np.sqrt(3.0) / 4.0 * (edge_len_m * panel.mesh_scale) ** 2 * 3.0
    # YY: no Steiner points on any segment, so an interior stitch line keeps exactly its sampled vertices
    result = triangle.triangulate(
        {"vertices": np.asarray(points), "segments": np.asarray(segments)},
        f"pq{MIN_ANGLE_DEG:.0f}a{max_area:.10f}{'YY' if panel.sites else 'Y'}Q",
    )
    uv = np.asarray(result["vertices"], dtype=np.float64)
    faces = np.asarray(result["triangles"], dtype=np.int64)
    if not np.allclose(uv[:n_boundary], outline):
        raise ValueError(f"panel {panel.name}: the mesher moved outline points")
    e1, e2 = uv[faces[:, 1]] - uv[faces[:, 0]], uv[faces[:, 2]] - uv[faces[:, 0]]
    flip = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0] < 0
    faces[flip] = faces[flip][:, ::-1]
    if panel.placement.params.get("inside_out"):
        # a lining that closes a tube with its host's loose layer (a pouch pocket's back) faces the other way
        faces = faces[:, ::-1].copy()
    uv, faces, loose, under = _cut_loose(panel, uv, faces, line_vertices)
    return PanelMesh(uv, faces, edge_vertices, line_vertices, loose, button_vertices=tuple(button_vertices),
                     under_line_vertices=under)


def _cut_loose(panel: PatternPanel, uv: np.ndarray, faces: np.ndarray, line_vertices: dict[str, np.ndarray]
               ) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Each site's covered faces get their own copies of the site's line vertices (not of each chain's two ends):
    three sheets (host outside, host under, sewn-on panel) would otherwise meet at every seam edge. Returns the
    grown vertices and faces, each site's copies, and each line's vertices on the loose side."""
    loose: dict[str, np.ndarray] = {}
    under: dict[str, np.ndarray] = {}
    faces = faces.copy()
    for site in panel.sites:
        covered = points_in_polygon(uv[faces].mean(axis=1), np.asarray(site.region_m, dtype=np.float64))
        remap: dict[int, int] = {}
        for chain in site.chains():
            names = [site.line_name(k) for k in chain]
            ids = np.concatenate([line_vertices[n][:-1] for n in names] + [line_vertices[names[-1]][-1:]])
            inner = ids[1:-1]
            remap.update(zip(inner.tolist(), range(len(uv) + len(remap), len(uv) + len(remap) + len(inner))))
        inner_all = np.fromiter(remap.keys(), dtype=np.int64, count=len(remap))
        sub = faces[covered]
        faces[covered] = np.vectorize(lambda v: remap.get(int(v), int(v)))(sub) if len(sub) else sub
        for name, _, _ in site.lines():
            under[name] = np.array([remap.get(int(v), int(v)) for v in line_vertices[name]], dtype=np.int64)
        uv = np.concatenate([uv, uv[inner_all]])
        loose[site.name] = np.fromiter(remap.values(), dtype=np.int64, count=len(remap))
    return uv, faces, loose, under


def points_in_polygon(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """[n] bool: each 2D point strictly inside the polygon (even-odd ray casting)."""
    x, y = points[:, 0], points[:, 1]
    inside = np.zeros(len(points), dtype=bool)
    for (x0, y0), (x1, y1) in zip(polygon, np.roll(polygon, -1, axis=0)):
        crosses = (y0 > y) != (y1 > y)
        with np.errstate(divide="ignore", invalid="ignore"):
            x_hit = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
        inside ^= crosses & (x < x_hit)
    return inside


def mesh_pattern(pattern: Pattern, vertex_budget: int) -> tuple[list[PanelMesh], float]:
    """Every panel meshed for ``vertex_budget`` vertices in all; returns the meshes and the edge length used."""
    edge_len_m = edge_len_for_budget(pattern, vertex_budget)
    target = 0.9 * vertex_budget
    for _ in range(4):
        counts = edge_sample_counts(pattern, edge_len_m)
        meshes = [mesh_panel(p, counts, edge_len_m) for p in pattern.panels]
        total = sum(len(m.uv_m) for m in meshes)
        if total <= target:
            return meshes, edge_len_m
        # small panels carry many outline points for their area: grow the edge until the count fits
        edge_len_m *= float(np.sqrt(total / (0.95 * target)))
    raise ValueError(f"pattern {pattern.kind}: {total} vertices for a budget of {vertex_budget}")
