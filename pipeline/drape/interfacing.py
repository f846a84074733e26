"""The drape's stiffer triangles: a sewn garment's interfaced panels (waistbands) keep their stiffness on the
deformed, remeshed mesh that is draped.

The template stage writes each panel's stretch multiple into ``template.panels.npz``; the garment draped later has
other faces, so each takes the panel of the template face its centroid lies on (as the texture's panel charts do).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

def face_stretch_scale(workdir: Path, vertices_m: np.ndarray, faces: np.ndarray) -> np.ndarray | None:
    """[T] stretch stiffness multiple of each face of the garment to drape, or None where the template was not sewn
    (or its panels file predates the multiples): the fabric's own everywhere."""
    from pipeline.template.sewn import PANEL_STRETCH_KEY, PANELS_NAME
    from pipeline.texture.panel_uv import panel_of_faces, sewn_pattern_chart

    panels_path = Path(workdir) / PANELS_NAME
    if not panels_path.is_file():
        return None
    with np.load(panels_path) as panels:
        if PANEL_STRETCH_KEY not in panels:
            return None
        panel_scale = panels[PANEL_STRETCH_KEY].astype(np.float64)
    if np.all(panel_scale == 1.0):
        return None
    found = sewn_pattern_chart(workdir)
    if found is None:
        return None
    chart, face_panel = found
    return panel_scale[panel_of_faces(chart, face_panel, np.asarray(vertices_m, dtype=np.float64), faces)]
