"""The template's guarantees, measured: these numbers land in metrics.json and the tests assert on them."""

from __future__ import annotations

import numpy as np

from pipeline.body import Body
from pipeline.geometry import (
    degenerate_face_count,
    edge_length_cv,
    is_connected_manifold_with_boundary,
    min_angle_deg,
    self_intersection_count,
)
from pipeline.geometry.clearance import vertex_clearance_m
from pipeline.parse.lexicon import BOTTOMS

FIT_ZONE_RADIUS_M = 0.08
"""Vertices this close to the fitted landmarks (shoulder tops for tops, the waistband for bottoms) form the
fit zone whose median clearance says whether the garment rests on the body or floats."""


def fit_zone_mask(body: Body, vertices: np.ndarray, category: str) -> np.ndarray:
    """Vertices [V] bool in the zone the garment hangs from."""
    lm = body.landmarks
    if category in BOTTOMS:
        top = vertices[:, 1].max()
        return vertices[:, 1] > top - 0.04
    mask = np.zeros(len(vertices), dtype=bool)
    for side in "lr":
        mid = 0.5 * (lm[f"shoulder_{side}"] + lm["neck_base"])
        mask |= (np.linalg.norm(vertices - mid, axis=1) < FIT_ZONE_RADIUS_M) & (vertices[:, 1] > mid[1] - 0.02)
    return mask


def template_metrics(body: Body, vertices: np.ndarray, faces: np.ndarray, labels: list[str], category: str) -> dict:
    """Opening count and labels, manifold flag, smallest angle, edge CV, self-intersections, clearance, counts."""
    clearance = vertex_clearance_m(body, vertices)
    zone = fit_zone_mask(body, vertices, category)
    return {
        "category": category,
        "opening_count": len(labels),
        "opening_labels": list(labels),
        "manifold_with_boundary": bool(is_connected_manifold_with_boundary(vertices, faces)),
        "min_angle_deg": round(min_angle_deg(vertices, faces), 4),
        "edge_length_cv": round(edge_length_cv(vertices, faces), 5),
        "degenerate_faces": degenerate_face_count(vertices, faces),
        "self_intersections": self_intersection_count(vertices, faces),
        "min_body_clearance_m": round(float(clearance.min()), 6),
        "fit_zone_median_clearance_m": round(float(np.median(clearance[zone])), 6) if zone.any() else None,
        "vertex_count": int(len(vertices)),
        "face_count": int(len(faces)),
    }


HEM_BAND_M = 0.25
"""A hem's points lie this close above its lowest point (its sides hang a few centimetres off level at most)."""
HEM_SIDE_HALF_ANGLE_DEG = 30.0
"""The hem's sides and centres are its points within this angle of the side seams and of the centre lines."""


def hem_side_rise_m(loop_points: np.ndarray) -> tuple[float, float]:
    """(mean height of the hem near the side seams minus near the centre lines, max - min height), metres, over
    the loop's points whose neighbours run more across than down and that lie within ``HEM_BAND_M`` of its lowest
    point (a wrap skirt's hem loop also climbs its front edge to the waist and runs along the overlap's free top
    corner there); the body faces +Z, so the sides are at +-90 deg from +Z."""
    step = np.roll(loop_points, -1, axis=0) - np.roll(loop_points, 1, axis=0)
    across = np.abs(step[:, 1]) < np.hypot(step[:, 0], step[:, 2])
    low = loop_points[:, 1] < loop_points[:, 1].min() + HEM_BAND_M
    hem_points = loop_points[across & low]
    angle = np.degrees(np.arctan2(hem_points[:, 0], hem_points[:, 2]))
    off_side = np.minimum(np.abs(angle - 90.0), np.abs(angle + 90.0))
    off_centre = np.minimum(np.abs(angle), 180.0 - np.abs(angle))
    y = hem_points[:, 1]
    return (float(y[off_side < HEM_SIDE_HALF_ANGLE_DEG].mean() - y[off_centre < HEM_SIDE_HALF_ANGLE_DEG].mean()),
            float(y.max() - y.min()))
