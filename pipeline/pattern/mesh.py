"""Panels to triangles: every edge sampled at the target edge length (a stitched pair of edges gets the same
count on both sides, so the stitch pairs vertices one to one), the inside meshed by Shewchuk's Triangle with no
extra points on the outline or on fold lines."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.pattern.model import Pattern, PatternPanel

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
    """[t, 3] counter-clockwise in pattern space."""
    edge_vertices: tuple[np.ndarray, ...]
    """Per outline edge, its vertex indices from the edge's start corner to its end corner."""
    button_vertices: tuple[np.ndarray, ...] = ()
    """Per button of the panel, its vertex indices: the centre, then the rim ring."""


def edge_len_for_budget(pattern: Pattern, vertex_budget: int, fill: float = 0.85) -> float:
    """Edge length of an equilateral mesh over every panel's area with ``fill`` x ``vertex_budget`` vertices."""
    area_m2 = sum(abs(p.area_m2()) for p in pattern.panels)
    return float(np.sqrt(2.0 * area_m2 / (np.sqrt(3.0) * fill * vertex_budget)))


def edge_sample_counts(pattern: Pattern, edge_len_m: float) -> dict[tuple[str, int], int]:
    """Points per edge (ends included); both edges of a stitch get the larger of their two counts."""
    counts = {
        (p.name, i): max(2, int(round(p.edge_length_m(i) / (edge_len_m * p.mesh_scale))) + 1)
        for p in pattern.panels
        for i in range(len(p.edges))
    }
    for s in pattern.stitches:
        ka, kb = (s.a.panel, s.a.edge), (s.b.panel, s.b.edge)
        counts[ka] = counts[kb] = max(counts[ka], counts[kb])
    return counts


def _fold_segments(panel: PatternPanel, outline: np.ndarray, edge_len_m: float) -> list[np.ndarray]:
    """Vertical fold lines clipped to the panel, as sampled polylines strictly inside it."""
    lines = []
    for fold in panel.folds:
        for u in (fold.u_from_m, fold.u_to_m):
            v_hits = _vertical_hits(outline, u)
            if len(v_hits) < 2:
                continue
            lo, hi = min(v_hits), max(v_hits)
            n = max(2, int(round((hi - lo) / edge_len_m)) + 1)
            vs = np.linspace(lo, hi, n)[1:-1]
            if len(vs):
                lines.append(np.stack([np.full_like(vs, u), vs], 1))
    return lines


def _vertical_hits(outline: np.ndarray, u: float) -> list[float]:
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
    result = triangle.triangulate(
        {"vertices": np.asarray(points), "segments": np.asarray(segments)},
        f"pq{MIN_ANGLE_DEG:.0f}a{max_area:.10f}YQ",
    )
    uv = np.asarray(result["vertices"], dtype=np.float64)
    faces = np.asarray(result["triangles"], dtype=np.int64)
    if not np.allclose(uv[:n_boundary], outline):
        raise ValueError(f"panel {panel.name}: the mesher moved outline points")
    e1, e2 = uv[faces[:, 1]] - uv[faces[:, 0]], uv[faces[:, 2]] - uv[faces[:, 0]]
    flip = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0] < 0
    faces[flip] = faces[flip][:, ::-1]
    return PanelMesh(uv, faces, edge_vertices, tuple(button_vertices))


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
