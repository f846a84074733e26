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


def over_the_shoulders(body, v: np.ndarray, below_m: float = 0.03) -> int:
    """How many of the points ``v`` lie over the top of the shoulder line, from beside the neck to 3.5 cm inside
    the shoulder point (|x| 0.08-0.20 m on the reference body), less than ``below_m`` under its height there."""
    from pipeline.pattern.fit import shoulder_top_profile

    ax = np.abs(v[:, 0])
    near = (ax > 0.08) & (ax < 0.5 * body.measurements.shoulder_width_m - 0.035)
    return int(np.sum(v[near, 1] > shoulder_top_profile(body, ax[near]) - below_m))


def neck_edge_sag_m(t, panel: str) -> float:
    """Cut height minus settled height of a torso panel's neck edges in the sewn template ``t``, averaged within
    4 cm of the centre (pattern V is world height on a torso panel)."""
    i = t.pattern.panel_index(panel)
    mesh = t.sewn.meshes[i]
    local = np.unique(np.concatenate([mesh.edge_vertices[k] for k, e in enumerate(t.pattern.panels[i].edges)
                                      if e.label.startswith("neck")]))
    centre = local[np.abs(mesh.uv_m[local, 0]) < 0.04]
    offsets = np.cumsum([0] + [len(m.uv_m) for m in t.sewn.meshes])
    settled = t.sewn.garment.vertices_m[t.sewn.garment.vertex_map[offsets[i] + centre], 1]
    return float(mesh.uv_m[centre, 1].mean() - settled.mean())
