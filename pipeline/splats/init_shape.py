"""Gaussians shaped by the guide's colour field at initialisation: narrow across colour edges, long along them.

Why: flat Gaussians on one surface all meet a pixel's ray at the same depth, so the compositor's centre-depth order
lets the ones nearer the camera cover their neighbours. A print edge then moves by a fraction of a Gaussian's width
towards whichever side faces the camera: up in views from above, down from below. SH-0 colours cannot undo a shift
whose sign depends on the view. Narrowing each Gaussian across the local colour gradient (and lengthening it
along the edge, keeping its area, hence the coverage) shrinks that shift where it matters and leaves flat-coloured
regions as they were: +0.3-0.6 dB on stripes after training. (Most of the +-36 deg loss first blamed on this
order came from the renderer's old 0.3 px^2 dilation: ``pipeline.render.gaussian_project``, BENCHMARKS.md.)
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch

from pipeline.splats.gaussians import GaussianSet, rotmat_to_quat

DISC_WIDTH = 0.6
"""Disc standard deviation in sample spacings (as ``init_from_template``): overlapping into a closed surface."""
DISC_THICKNESS = 0.1
"""Standard deviation along the normal, in sample spacings."""


def colour_structure(
    colour_fn: Callable[[np.ndarray], np.ndarray], points_m: np.ndarray, tangents: tuple[np.ndarray, np.ndarray],
    step_m: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Colour-edge direction and strength at ``points_m [N, 3]`` from central differences along two tangents.

    Returns the unit in-plane gradient direction ``[N, 3]`` (across the edge), the colour change over one
    ``2 * step_m`` along it (``[N]``, RGB distance) and the change along the edge (``[N]``).
    """
    t1, t2 = tangents
    n = len(points_m)
    # One call for all four stencil points: the guide's field costs mostly per call, not per point.
    stencil = np.concatenate([points_m + step_m * t1, points_m - step_m * t1,
                              points_m + step_m * t2, points_m - step_m * t2])
    c = colour_fn(stencil)
    d1, d2 = c[:n] - c[n:2 * n], c[2 * n:3 * n] - c[3 * n:]
    # Structure tensor of the colour field in the (t1, t2) plane; its leading eigenvector crosses the edge.
    a, b, d = (d1 * d1).sum(-1), (d1 * d2).sum(-1), (d2 * d2).sum(-1)
    angle = 0.5 * np.arctan2(2.0 * b, a - d)
    spread = np.sqrt(0.25 * (a - d) ** 2 + b * b)
    across = np.sqrt(np.maximum(0.5 * (a + d) + spread, 0.0))
    along = np.sqrt(np.maximum(0.5 * (a + d) - spread, 0.0))
    direction = np.cos(angle)[:, None] * t1 + np.sin(angle)[:, None] * t2
    return direction, across, along


def edge_aspect(across: np.ndarray, along: np.ndarray, full_change: float, max_aspect: float) -> np.ndarray:
    """``[N]`` aspect ratio >= 1: ``max_aspect`` where the colour changes by ``full_change`` across the point and
    not along it (a straight edge), 1 in flat colour or at corners (where the colour changes both ways)."""
    strength = np.clip(across / max(full_change, 1e-9), 0.0, 1.0)
    straight = 1.0 - np.clip(along / np.maximum(across, 1e-9), 0.0, 1.0)
    return 1.0 + (max_aspect - 1.0) * strength * straight


EDGE_FULL_CHANGE = 0.5
"""RGB distance across two half-spacings at which a point counts as fully on an edge (a white-on-red stripe edge
changes by about 1.2 over its 8 mm ramp; fabric mottling by under 0.1)."""


def shape_across_edges(
    gaussians: GaussianSet, normals: np.ndarray, spacing_m: float,
    structure: tuple[np.ndarray, np.ndarray, np.ndarray], max_aspect: float,
) -> np.ndarray:
    """Turn each flat disc so its first axis crosses the local colour edge and squeeze it by the edge's aspect.

    The disc keeps its area (``w / a`` across, ``w * a`` along), so the surface stays as covered as before.
    Returns the ``[N]`` aspect ratios used (1 in flat colour).
    """
    direction, across, along = structure
    aspect = edge_aspect(across, along, EDGE_FULL_CHANGE, max_aspect)
    rot = np.stack([direction, np.cross(normals, direction), normals], axis=2)
    width = DISC_WIDTH * spacing_m
    scales = np.stack([width / aspect, width * aspect, np.full(len(aspect), DISC_THICKNESS * spacing_m)], axis=1)
    gaussians.quats = torch.tensor(rotmat_to_quat(rot), dtype=torch.float32)
    gaussians.log_scales = torch.tensor(np.log(scales), dtype=torch.float32)
    return aspect
