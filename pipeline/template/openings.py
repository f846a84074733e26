"""The openings of each category: how each is cut into the closed garment surface, and how loops get labels.

Conventions: ``arm_l`` / ``leg_l`` are the garment's left, the +X side of a body facing +Z.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from pipeline.body import Body
from pipeline.errors import PipelineError
from pipeline.template.cut import cut_away, largest_piece
from pipeline.template.field import smooth_min
from pipeline.template.params import BOTTOMS, OPENINGS, TemplateParams


CUT_ROUNDING_M = 0.025
"""Where two cutting surfaces meet, their smooth minimum rounds the opening's corner over this width (a sharp
corner in a boundary loop would force a triangle under the 20 deg bound)."""
NECK_TUBE_MARGIN_M = 0.035
"""The neck opening reaches at most this far beyond the garment's neck tube (ease included)."""


class TemplateError(PipelineError):
    """The template generator could not produce a garment meeting its guarantees (a bug, not a user error)."""

    code = "template_failed"


@dataclass(frozen=True)
class Opening:
    label: str
    loop: np.ndarray
    """Ordered vertex indices [L]."""
    perimeter_m: float
    center_m: np.ndarray

    def to_dict(self) -> dict:
        return {
            "label": self.label,
            "loop": [int(i) for i in self.loop],
            "perimeter_m": round(float(self.perimeter_m), 6),
            "center_m": [round(float(c), 6) for c in self.center_m],
        }


def _arm_axis(body: Body, side: str) -> tuple[np.ndarray, np.ndarray]:
    lm = body.landmarks
    shoulder, wrist = lm[f"shoulder_{side}"], lm[f"wrist_{side}"]
    return shoulder, (wrist - shoulder) / np.linalg.norm(wrist - shoulder)


def _side_sign(side: str) -> float:
    return 1.0 if side == "l" else -1.0


def armhole_values(params: TemplateParams, body: Body, side: str, points: np.ndarray) -> np.ndarray:
    """Positive beyond the armhole plane (leaning in towards the neck by ``strap_tilt``)."""
    armpit_y = body.measurements.heights_m["armpit"]
    lateral = _side_sign(side) * points[:, 0] - params.armhole_x_m
    return (lateral + params.strap_tilt * (points[:, 1] - armpit_y)) / np.hypot(1.0, params.strap_tilt)


def sleeve_values(params: TemplateParams, body: Body, side: str, points: np.ndarray) -> np.ndarray:
    """Positive beyond the sleeve end (a plane across the arm) and outside the armhole plane."""
    shoulder, axis = _arm_axis(body, side)
    along = (points - shoulder) @ axis - params.sleeve_end_m
    return smooth_min(along, _side_sign(side) * points[:, 0] - params.armhole_x_m, CUT_ROUNDING_M)


def neckline_values(params: TemplateParams, body: Body, points: np.ndarray) -> np.ndarray:
    """Positive above the neckline (level at the back of the neck, dipping ``neck_drop_m`` at the front) and
    within an elliptic tube around the neck, so a loose fit's raised shoulders are not cut away with the head."""
    neck = body.landmarks["neck_base"]
    front = np.clip((points[:, 2] - neck[2] + 0.02) / 0.1, 0.0, 1.0)
    scoop = np.exp(-((points[:, 0] / params.neck_width_m) ** 2)) * front**2
    above = points[:, 1] - (neck[1] + 0.01 - params.neck_drop_m * scoop)
    radius = body.measurements.neck_girth_m / (2 * np.pi) + params.ease_m + NECK_TUBE_MARGIN_M
    across = points[:, 0] / radius
    along = (points[:, 2] - neck[2] - 0.015) / (radius + 0.03)
    inside_tube = (1.0 - np.sqrt(across**2 + along**2)) * radius
    return smooth_min(above, inside_tube, CUT_ROUNDING_M)


def _hem_height(params: TemplateParams, body: Body, points: np.ndarray) -> np.ndarray:
    zc = body.landmarks["hips"][2]
    return params.hem_y_m + params.hem_tilt_m * np.clip((points[:, 2] - zc) / 0.15, -1.0, 1.0)


def cut_openings(vertices: np.ndarray, faces: np.ndarray, params: TemplateParams, body: Body):
    """Cut the category's openings into the closed surface and keep the garment piece."""
    lm = body.landmarks
    v, f = vertices, faces
    if params.category not in BOTTOMS:
        for side in "lr":
            values = (
                armhole_values(params, body, side, v)
                if params.sleeve_end_m is None
                else sleeve_values(params, body, side, v)
            )
            v, f = cut_away(v, f, values, seeds=lm[f"wrist_{side}"])
        v, f = cut_away(v, f, neckline_values(params, body, v), seeds=lm["head"] + np.array([0.0, 0.1, 0.0]))
    if params.hem_y_m is not None:
        v, f = cut_away(v, f, _hem_height(params, body, v) - v[:, 1])
    if params.waist_y_m is not None:
        v, f = cut_away(v, f, v[:, 1] - params.waist_y_m)
    if params.leg_hem_y_m is not None:
        v, f = cut_away(v, f, params.leg_hem_y_m - v[:, 1])
    return largest_piece(v, f)


def expected_centers(params: TemplateParams, body: Body) -> dict[str, np.ndarray]:
    """Where each opening's loop should be centred, for labelling."""
    lm, h = body.landmarks, body.measurements.heights_m
    centers: dict[str, np.ndarray] = {}
    for side in "lr":
        if params.sleeve_end_m is not None:
            shoulder, axis = _arm_axis(body, side)
            centers[f"arm_{side}"] = shoulder + params.sleeve_end_m * axis
        else:
            centers[f"arm_{side}"] = np.array([_side_sign(side) * params.armhole_x_m, h["armpit"] + 0.06, 0.0])
        knee, ankle = lm[f"knee_{side}"], lm[f"ankle_{side}"]
        if params.leg_hem_y_m is not None:
            t = (params.leg_hem_y_m - knee[1]) / (ankle[1] - knee[1])
            centers[f"leg_{side}"] = knee + t * (ankle - knee)
    centers["neck"] = lm["neck_base"].copy()
    if params.hem_y_m is not None:
        centers["hem"] = np.array([0.0, params.hem_y_m, lm["hips"][2]])
    if params.waist_y_m is not None:
        centers["waist"] = np.array([0.0, params.waist_y_m, lm["waist"][2]])
    return {label: centers[label] for label in OPENINGS[params.category]}


def label_loops(vertices: np.ndarray, loops: list[np.ndarray], params: TemplateParams, body: Body) -> list[Opening]:
    """Match boundary loops to the category's openings (nearest expected centres, one to one)."""
    expected = expected_centers(params, body)
    labels = list(expected)
    if len(loops) != len(labels):
        raise TemplateError(
            f"template: {params.category} came out with {len(loops)} boundary loops, expected {len(labels)} "
            f"({', '.join(labels)})"
        )
    centroids = np.stack([vertices[loop].mean(axis=0) for loop in loops])
    targets = np.stack([expected[k] for k in labels])
    cost = np.linalg.norm(centroids[:, None, :] - targets[None, :, :], axis=2)
    rows, cols = linear_sum_assignment(cost)
    openings = []
    for r, c in sorted(zip(rows, cols), key=lambda rc: rc[1]):
        loop = loops[r]
        ring = vertices[loop]
        perimeter = float(np.linalg.norm(ring - np.roll(ring, -1, axis=0), axis=1).sum())
        openings.append(Opening(label=labels[c], loop=loop, perimeter_m=perimeter, center_m=ring.mean(axis=0)))
    return openings
