"""A two-panel hood sewn to the neckline: each half's lower edge is sewn to its half of the front and back neck,
the halves are sewn to each other along the centre seam (up the back of the head and over the crown), and the
front edges are the face opening ``hood``. Sewn on, the hood replaces the ``neck`` opening.

Pattern of the left half: the front (face) edge at U = 0, U growing to the back, V up from the neckline; the
right half is its mirror image.
"""

from __future__ import annotations

from dataclasses import dataclass

from pipeline.pattern.library.common import mirrored, panel, stitch
from pipeline.pattern.model import PatternPanel, PatternStitch, Placement

HOOD_CROWN_EASE_M = 0.06
"""How far the hood's top stands above the crown of the head (room to pull it on)."""
HOOD_DEPTH_EASE_M = 0.07
"""Front-to-back room over the head's depth."""
HOOD_HEAD_CLEARANCE_M = 0.016
"""A settled hood rests on the head, and an ear's rim (a few millimetres round) would poke through a 2 cm
triangle lying 8 mm off it (the bump under an edge L on radius R is L^2 / 8R): the hood is held this far off."""


@dataclass(frozen=True)
class HoodCut:
    front_neck_m: float
    """Length of the half front neckline the hood is sewn to (side neck point to centre front)."""
    back_neck_m: float
    """Length of the half back neckline."""
    height_m: float
    """Centre-front neck to the top of the hood."""
    depth_m: float
    """Greatest front-to-back width of a half."""


def hood_cut(body, front_neck_m: float, back_neck_m: float, neck_front_y_m: float, rng) -> HoodCut:
    """The hood for ``body``: as tall as the centre-front neck to the crown plus ease, as deep as the head plus
    ease (the seed varies the ease by a centimetre or two)."""
    v = body.vertices
    head = v[v[:, 1] > body.landmarks["neck_top"][1]]
    top, depth = float(head[:, 1].max()), float(head[:, 2].max() - head[:, 2].min())
    return HoodCut(
        front_neck_m=front_neck_m, back_neck_m=back_neck_m,
        height_m=top + HOOD_CROWN_EASE_M + rng.uniform("hood_height", 0.0, 0.02) - neck_front_y_m,
        depth_m=max(depth + HOOD_DEPTH_EASE_M + rng.uniform("hood_depth", 0.0, 0.02), front_neck_m + back_neck_m + 0.02),
    )


def hood_panels(cut: HoodCut) -> tuple[PatternPanel, PatternPanel]:
    """(left half, right half). Edges: ``join_front`` / ``join_back`` (the neckline halves), ``seam`` (the
    centre seam from the back neck over the crown to the top of the face edge) and ``hood`` (the face edge)."""
    n_f, n = cut.front_neck_m, cut.front_neck_m + cut.back_neck_m
    h, d = cut.height_m, cut.depth_m
    top_front = (0.03, h)
    corners = [(0.0, 0.0), (n_f, 0.0), (n, 0.0), top_front]
    labels = ["join_front", "join_back", "seam", "hood"]
    # the centre seam bows out behind the head and rounds over the crown
    controls = {2: ((d + 0.05, 0.45 * h), (0.8 * d, h + 0.03))}
    left = panel("hood_l", corners, labels, Placement("hood", {"base_v_m": 0.0, "side": 1.0}), controls)
    right = mirrored(left, "hood_r")
    from dataclasses import replace

    right = replace(right, placement=Placement("hood", {"base_v_m": 0.0, "side": -1.0}))
    return left, right


def hood_stitches(hood_l: PatternPanel, hood_r: PatternPanel, front_left, front_right, back) -> tuple[PatternStitch, ...]:
    """Each half to its side of the neckline (edges given as (panel, label)), and the halves to each other."""
    return (
        stitch(hood_l, "join_front", *front_left),
        stitch(hood_l, "join_back", back, "neck_m"),
        stitch(hood_r, "join_front", *front_right),
        stitch(hood_r, "join_back", back, "neck_p"),
        stitch(hood_l, "seam", hood_r, "seam"),
    )


def clear_head(body, vertices, pattern, meshes, vertex_map):
    """The settled hood's vertices pushed out to HOOD_HEAD_CLEARANCE_M off the body (see there)."""
    import numpy as np

    from pipeline.template.fitting import push_outside

    offsets = np.cumsum([0] + [len(m.uv_m) for m in meshes])
    ids = [vertex_map[offsets[i]:offsets[i + 1]] for i, p in enumerate(pattern.panels) if p.placement.kind == "hood"]
    if not ids:
        return vertices
    ids = np.unique(np.concatenate(ids))
    # only round the head (above the neck): lower down the hood meets the bodice, which rests closer
    ids = ids[vertices[ids, 1] > body.landmarks["neck_top"][1] + 0.02]
    out = np.array(vertices, dtype=np.float64)
    out[ids] = push_outside(body, out[ids], HOOD_HEAD_CLEARANCE_M, rounds=8)
    return out
