"""Simulation readiness of a deformed mesh: the checks of pipeline.geometry, and restoring triangle angles."""

from __future__ import annotations

import numpy as np

from pipeline.deform.mesh_state import DeformMesh
from pipeline.deform.remesh import mean_edge_length
from pipeline.geometry.intersections import self_intersection_count
from pipeline.geometry.quality import edge_length_cv, min_angle_deg
from pipeline.geometry.topology import boundary_loops, is_connected_manifold_with_boundary


def ensure_min_angle(mesh: DeformMesh, min_angle: float) -> DeformMesh:
    """``mesh`` as is when its smallest angle is at least ``min_angle`` degrees, else repaired locally (flips,
    relaxation along the surface, collapses), which keeps the fine detail. The stage's metrics report the angle
    reached, so a mesh the repair cannot bring to the bound is visible, not hidden."""
    if min_angle_deg(mesh.verts, mesh.faces) >= min_angle:
        return mesh
    return mesh.angle_repaired(min_angle)


def mesh_report(verts_m: np.ndarray, faces: np.ndarray) -> dict[str, float | int | bool]:
    """Figures that say whether a garment mesh is simulation-ready (metres, degrees)."""
    return {
        "vertices": int(len(verts_m)),
        "faces": int(len(faces)),
        "openings": len(boundary_loops(faces)),
        "manifold": bool(is_connected_manifold_with_boundary(verts_m, faces)),
        "min_angle_deg": round(float(min_angle_deg(verts_m, faces)), 3),
        "edge_length_cv": round(float(edge_length_cv(verts_m, faces)), 4),
        "mean_edge_m": round(mean_edge_length(verts_m, faces), 5),
        "self_intersections": int(self_intersection_count(verts_m, faces)),
    }
