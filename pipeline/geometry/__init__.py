"""Mesh checks shared by the template, deform and drape stages (pure functions over vertex / face arrays)."""

from pipeline.geometry.intersections import self_intersecting_pairs, self_intersection_count
from pipeline.geometry.quality import (
    corner_angles_deg,
    degenerate_face_count,
    edge_length_cv,
    face_areas_m2,
    min_angle_deg,
    unique_edge_lengths_m,
)
from pipeline.geometry.topology import (
    boundary_edges,
    boundary_loops,
    connected_component_labels,
    is_connected_manifold_with_boundary,
    manifold_report,
)

__all__ = [
    "boundary_edges",
    "boundary_loops",
    "connected_component_labels",
    "corner_angles_deg",
    "degenerate_face_count",
    "edge_length_cv",
    "face_areas_m2",
    "is_connected_manifold_with_boundary",
    "manifold_report",
    "min_angle_deg",
    "self_intersecting_pairs",
    "self_intersection_count",
    "unique_edge_lengths_m",
]
