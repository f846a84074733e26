"""Keep the template outside the body: push vertices that sit inside the clearance band outwards."""

from __future__ import annotations

import numpy as np

from pipeline.body import Body


def push_outside(body: Body, vertices: np.ndarray, clearance_m: float, rounds: int = 4) -> np.ndarray:
    """Move every vertex closer than ``clearance_m`` to the body (or inside it) out to 1.3 x that clearance,
    along the direction away from its closest body point."""
    query = body.distance_query()
    v = vertices.copy()
    target = 1.3 * clearance_m
    for _ in range(rounds):
        distance = query.signed_distance(v)
        near = distance < clearance_m
        if not np.any(near):
            break
        closest = query.closest_points(v[near])
        away = v[near] - closest
        length = np.linalg.norm(away, axis=1, keepdims=True)
        # inside the body the vector to the closest point points inwards; flip it
        direction = np.where(distance[near, None] < 0, -away, away) / np.maximum(length, 1e-12)
        v[near] = closest + direction * target
    return v
