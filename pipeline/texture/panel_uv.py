"""UV charts from the sewing pattern: one chart per panel, in the panel's own metres, grain along v.

A sewn garment's texture is laid out as its cloth was cut: every panel of ``template.panels.npz`` becomes one
chart at one texel density for all panels (so a print of a given size in metres is the same size on every chart),
packed into the square atlas without rotation (the grain stays along v). The garment the texture stage paints is
the deformed (and remeshed) template, so each of its faces takes the panel of the template face it lies on, and
each corner the pattern coordinates of its projection onto that panel.
"""

from __future__ import annotations

import numpy as np

from pipeline.geometry.panel_chart import PanelChart
from pipeline.texture.uv import UVMesh


def panel_of_faces(chart: PanelChart, face_panel: np.ndarray, vertices_m: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """``[F]`` panel of each garment face: that of the template face its centroid projects onto."""
    template_face, _ = chart.project(vertices_m[faces].mean(axis=1))
    return face_panel[template_face]


def _corner_uvs(chart: PanelChart, face_panel: np.ndarray, vertices_m: np.ndarray, faces: np.ndarray,
                panel: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Split vertices (one per vertex and panel), their source vertex and pattern metres, and the faces on them."""
    keys = np.stack([faces.ravel(), np.repeat(panel, 3)], axis=1)
    unique, inverse = np.unique(keys, axis=0, return_inverse=True)
    uv_m = np.empty((len(unique), 2))
    for p in np.unique(unique[:, 1]):
        rows = unique[:, 1] == p
        own = face_panel == p
        panel_chart = PanelChart(chart.vertices_m, chart.faces[own], chart.face_uv_m[own])
        _, uv_m[rows] = panel_chart.project(vertices_m[unique[rows, 0]])
    return unique[:, 0], uv_m, inverse.reshape(faces.shape)


def _shelf_pack(sizes: np.ndarray, gap: float) -> tuple[np.ndarray, float, float]:
    """Lower-left corners of rectangles ``sizes [K, 2]`` laid in rows, tallest first (no rotation: the grain
    stays along v), for the row width whose layout has the smallest bounding square; returns (corners, width,
    height) of that layout."""
    padded = sizes + gap
    widths = np.linspace(padded[:, 0].max(), padded[:, 0].sum(), 48)
    layouts = [_rows(padded, gap, float(w)) for w in widths]
    return min(layouts, key=lambda layout: max(layout[1], layout[2]))


def _rows(padded: np.ndarray, gap: float, side: float) -> tuple[np.ndarray, float, float]:
    order = np.argsort(-padded[:, 1], kind="stable")
    corners = np.zeros_like(padded)
    x = y = row_h = width = 0.0
    for k in order:
        w, h = padded[k]
        if x > 0 and x + w > side + 1e-12:
            x, y, row_h = 0.0, y + row_h, 0.0
        corners[k] = (x + gap / 2, y + gap / 2)
        x += w
        row_h = max(row_h, h)
        width = max(width, x)
    return corners, width, y + row_h


def panel_unwrap(chart: PanelChart, face_panel: np.ndarray, vertices_m: np.ndarray, faces: np.ndarray,
                 texture_size_px: int, padding_px: int) -> UVMesh:
    """The garment split along its panels' seams, each panel one chart in pattern metres, packed in [0, 1]^2."""
    panel = panel_of_faces(chart, face_panel, vertices_m, faces)
    source, uv_m, split_faces = _corner_uvs(chart, face_panel, vertices_m, faces, panel)
    vertex_panel = np.zeros(len(source), dtype=np.int64)
    vertex_panel[split_faces.ravel()] = np.repeat(panel, 3)
    panels = np.unique(vertex_panel)
    lo = np.array([uv_m[vertex_panel == p].min(axis=0) for p in panels])
    hi = np.array([uv_m[vertex_panel == p].max(axis=0) for p in panels])
    # the padding is in texels, the layout in metres: iterate the metres-per-texel a few times
    metres_per_px = float((hi - lo).max()) / texture_size_px
    for _ in range(4):
        corners, width, height = _shelf_pack(hi - lo, 2 * padding_px * metres_per_px)
        metres_per_px = max(width, height) / texture_size_px
    scale = 1.0 / max(width, height)
    index = np.searchsorted(panels, vertex_panel)
    uvs = (uv_m - lo[index] + corners[index]) * scale
    e1, e2 = uvs[split_faces[:, 1]] - uvs[split_faces[:, 0]], uvs[split_faces[:, 2]] - uvs[split_faces[:, 0]]
    area = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]).sum()
    return UVMesh(vertices_m=np.asarray(vertices_m, dtype=np.float64)[source], faces=split_faces.astype(np.int64),
                  uvs=uvs, source_vertex=source.astype(np.int64), charts=int(len(panels)), utilization=float(area))


def sewn_pattern_chart(workdir) -> tuple[PanelChart, np.ndarray] | None:
    """The template's panel chart and per-face panels from ``template.ply`` + ``template.panels.npz``, or None
    when the template was not sewn (or its panels file predates per-face panels)."""
    from pathlib import Path

    from pipeline.geometry.panel_chart import load_panel_chart
    from pipeline.template.io import read_template_ply
    from pipeline.template.sewn import PANELS_NAME

    workdir = Path(workdir)
    panels_path, template_path = workdir / PANELS_NAME, workdir / "template.ply"
    if not panels_path.is_file() or not template_path.is_file():
        return None
    with np.load(panels_path) as panels:
        if "face_panel" not in panels:
            return None
        face_panel = panels["face_panel"].astype(np.int64)
    vertices, faces = read_template_ply(template_path)
    chart = load_panel_chart(panels_path, vertices, faces)
    if chart is None or len(face_panel) != len(faces):
        return None
    return chart, face_panel
