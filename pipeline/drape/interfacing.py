"""The drape's stiffer and softer triangles: a sewn garment's interfaced panels (waistbands) keep their stiffness,
and its pressed creases (the lapels' roll lines, a fall collar's fold) their softness, on the deformed, remeshed
mesh that is draped.

The template stage writes each panel's stretch multiple and each face's bending multiple into
``template.panels.npz``; the garment draped later has other faces, so each takes the multiples of the template
faces it lies on (as the texture's panel charts do).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np


def _template_values(workdir: Path, key: str) -> np.ndarray | None:
    """``template.panels.npz``'s ``key`` as float64, or None where the file or the key (an older file) is absent,
    or every value is 1 (nothing to carry)."""
    from pipeline.template.sewn import PANELS_NAME

    panels_path = Path(workdir) / PANELS_NAME
    if not panels_path.is_file():
        return None
    with np.load(panels_path) as panels:
        if key not in panels:
            return None
        values = panels[key].astype(np.float64)
    return None if np.all(values == 1.0) else values


def face_stretch_scale(workdir: Path, vertices_m: np.ndarray, faces: np.ndarray) -> np.ndarray | None:
    """[T] stretch stiffness multiple of each face of the garment to drape, or None where the template was not sewn
    (or its panels file predates the multiples): the fabric's own everywhere."""
    from pipeline.template.sewn import PANEL_STRETCH_KEY
    from pipeline.texture.panel_uv import panel_of_faces, sewn_pattern_chart

    panel_scale = _template_values(workdir, PANEL_STRETCH_KEY)
    if panel_scale is None:
        return None
    found = sewn_pattern_chart(workdir)
    if found is None:
        return None
    chart, face_panel = found
    return panel_scale[panel_of_faces(chart, face_panel, np.asarray(vertices_m, dtype=np.float64), faces)]


def face_bend_scale(workdir: Path, vertices_m: np.ndarray, faces: np.ndarray) -> np.ndarray | None:
    """[T] bending stiffness multiple of each face of the garment to drape, or None where the template was not sewn,
    creased nothing, or its panels file predates the creases: the fabric's own everywhere.

    A face takes the smallest multiple of the template faces its centroid and its three corners lie on. The crease
    is one template triangle wide along the seam it folds over, and the fold is that seam: a remeshed face
    straddling the seam has its centroid on either side, and by its centroid alone a coarser mesh could lose the
    crease just where the cloth turns (the engine's bending edge takes the smaller multiple of its two faces, so one
    creased face each side of the fold softens it)."""
    from pipeline.template.sewn import FACE_BEND_KEY
    from pipeline.texture.panel_uv import sewn_pattern_chart

    template_scale = _template_values(workdir, FACE_BEND_KEY)
    if template_scale is None:
        return None
    found = sewn_pattern_chart(workdir)
    if found is None or len(found[1]) != len(template_scale):
        return None
    chart, _ = found
    vertices_m, faces = np.asarray(vertices_m, dtype=np.float64), np.asarray(faces, dtype=np.int64)
    on_centroid, _ = chart.project(vertices_m[faces].mean(axis=1))
    on_corner, _ = chart.project(vertices_m)
    return np.minimum(template_scale[on_centroid], template_scale[on_corner[faces]].min(axis=1))
