"""Clearance between a garment and the body it is made for."""

from __future__ import annotations

import numpy as np

from pipeline.body import Body, signed_distance_to_body


def vertex_clearance_m(body: Body, vertices: np.ndarray) -> np.ndarray:
    """Signed distance [V] (m) of each garment vertex to the body, positive outside."""
    return signed_distance_to_body(body, np.asarray(vertices, dtype=np.float64))


def min_clearance_m(body: Body, vertices: np.ndarray) -> float:
    """The smallest garment-to-body clearance (m); negative where a vertex is inside the body."""
    return float(vertex_clearance_m(body, vertices).min())
