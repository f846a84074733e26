"""Measures on a sewn template's panels, shared by the sewing tests."""

from __future__ import annotations

import numpy as np


def distance_to_panel_m(t, points: np.ndarray, name: str) -> np.ndarray:
    """Distance of ``points`` to the sewn surface of panel ``name`` of the sewn template ``t`` (its own faces)."""
    import gpytoolbox

    g = t.sewn.garment
    faces = g.faces[g.face_panel == t.pattern.panel_index(name)]
    d2, _, _ = gpytoolbox.squared_distance(np.ascontiguousarray(points, dtype=np.float64), g.vertices_m, faces,
                                           use_cpp=True)
    return np.sqrt(d2)
