"""Reading the cut off the body: heights and widths a pattern maker would take with a tape, here taken off the
mesh (the shoulder line over the trapezius, the arm's girth)."""

from __future__ import annotations

import numpy as np

SHOULDER_CLEARANCE_M = 0.018


def shoulder_top_profile(body, xs_m: np.ndarray, half_depth_m: float = 0.06) -> np.ndarray:
    """Highest body point over the shoulders at each |x| in ``xs_m`` (within ``half_depth_m`` of the body's
    mid-plane, arms excluded by the slab's width)."""
    v = body.vertices
    out = np.zeros(len(xs_m))
    for k, x in enumerate(xs_m):
        near = (np.abs(np.abs(v[:, 0]) - x) < 0.012) & (np.abs(v[:, 2] - body.landmarks["neck_base"][2]) < half_depth_m)
        near &= (v[:, 1] > body.measurements.heights_m["armpit"]) & (v[:, 1] < body.landmarks["neck_base"][1] + 0.04)
        out[k] = v[near, 1].max() if np.any(near) else body.measurements.heights_m["shoulder"]
    return out


def shoulder_line(body, neck_x_m: float, shoulder_x_m: float) -> tuple[float, float]:
    """Heights (side neck point, shoulder point) of a straight shoulder seam that clears the body between them."""
    xs = np.linspace(neck_x_m, shoulder_x_m, 12)
    top = shoulder_top_profile(body, xs) + SHOULDER_CLEARANCE_M
    # the lowest straight line above every sample: pin its ends to the profile's ends, then lift it uniformly
    t = (xs - xs[0]) / (xs[-1] - xs[0])
    y_np, y_sp = top[0], top[-1]
    lift = float(np.max(top - (y_np + t * (y_sp - y_np))))
    return float(y_np + max(lift, 0.0)), float(y_sp + max(lift, 0.0))


def arm_girth_m(body, side: str = "l", fraction: float = 0.25) -> float:
    """Girth of the arm ``fraction`` of the way from the shoulder to the wrist joint (its perimeter's convex
    hull, cut across the arm's axis)."""
    from scipy.spatial import ConvexHull

    a, b = body.landmarks[f"shoulder_{side}"], body.landmarks[f"wrist_{side}"]
    d = (b - a) / np.linalg.norm(b - a)
    p = a + fraction * np.linalg.norm(b - a) * d
    rel = body.vertices - p
    along = rel @ d
    ring = rel[(np.abs(along) < 0.01) & (np.linalg.norm(rel - along[:, None] * d, axis=1) < 0.09)]
    e0 = np.cross(d, [0.0, 0.0, 1.0])
    e0 /= np.linalg.norm(e0)
    e1 = np.cross(d, e0)
    flat = np.stack([ring @ e0, ring @ e1], 1)
    hull = ConvexHull(flat)
    return float(hull.area)  # in 2D, ConvexHull.area is the perimeter
