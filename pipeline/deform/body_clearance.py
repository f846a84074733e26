"""The deformed garment kept off the body it was made for: the deformer fits views and knows nothing of the body,
so where the guidance pulls the surface inwards (a trouser's crotch, the inner thighs) it can end inside the body.

Every vertex nearer the body than the template's clearance is moved out to it (``lift_off_body``, as the sewn
template is), and the result is judged against the full body by ipctk. A garment that crosses the body cannot be
draped (the fit gives up) and shows the body through it in a viewer or an engine.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from pipeline.drape.checks import mesh_edges


def made_for_body(workdir: Path):
    """The body the template was made for (``template.body.json``), the reference body when the file is absent."""
    from pipeline.body import load_body
    from pipeline.template.io import BODY_NAME, read_made_for

    return load_body(read_made_for(Path(workdir) / BODY_NAME))


def clear_of_body(body, vertices_m: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, dict[str, Any]]:
    """``vertices_m`` with what lies nearer ``body`` than the template's clearance moved out to it, and what was
    done: whether it crossed the body before and after, vertices moved, the largest move (mm)."""
    from pipeline.cloth.contact_check import cloth_crosses
    from pipeline.pattern.sewing import PatternSewConfig, SewingFailed, final_clearance_m, lift_off_body
    from pipeline.template.fitting import push_outside

    edges = mesh_edges(faces)
    edge_len_m = float(np.percentile(np.linalg.norm(vertices_m[edges[:, 1]] - vertices_m[edges[:, 0]], axis=1), 90))
    clearance_m = final_clearance_m(edge_len_m, PatternSewConfig().final_clearance_m)
    crossed = cloth_crosses(vertices_m, faces, body.vertices, body.faces)
    try:
        cleared = lift_off_body(body, vertices_m, faces, clearance_m)
    except SewingFailed:
        cleared = push_outside(body, vertices_m, clearance_m, rounds=8)  # the nearest it gets; said in the report
    moved_m = np.linalg.norm(cleared - vertices_m, axis=1)
    return cleared, {
        "clearance_m": round(clearance_m, 5),
        "crossed_body": bool(crossed),
        "crosses_body": bool(cloth_crosses(cleared, faces, body.vertices, body.faces)),
        "vertices_moved": int(np.count_nonzero(moved_m > 1e-9)),
        "max_move_mm": round(float(moved_m.max()) * 1000, 2),
    }
