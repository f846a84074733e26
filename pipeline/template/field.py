"""The garment as an implicit volume: the body's distance field offset by the ease, united with flare shapes.

The field is negative inside the garment volume; its zero set (marching cubes) is a closed surface around
the body region the garment covers, from which the openings are cut afterwards.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from pipeline.body import Body
from pipeline.body.sections import central_component, section_components
from pipeline.template.params import BOTTOMS, TemplateParams

BLEND_M = 0.03
"""Radius of the smooth union between the body offset and the flare shapes (skirt cone, trouser flares)."""


@dataclass(frozen=True)
class GarmentField:
    values: np.ndarray
    """[NX, NY, NZ] field samples (m), negative inside the garment volume."""
    origin_m: np.ndarray
    spacing_m: float


def smooth_min(a: np.ndarray, b: np.ndarray, k: float) -> np.ndarray:
    """Polynomial smooth minimum: min(a, b) rounded over a band of width ``k``."""
    h = np.clip(k - np.abs(a - b), 0.0, None) / k
    return np.minimum(a, b) - h * h * k * 0.25


def _smoothstep(x: np.ndarray, lo: float, hi: float) -> np.ndarray:
    t = np.clip((x - lo) / (hi - lo), 0.0, 1.0)
    return t * t * (3 - 2 * t)


def garment_box(params: TemplateParams, body: Body) -> tuple[np.ndarray, np.ndarray]:
    """The axis-aligned box (lo [3], hi [3]) the garment surface is extracted in, a margin beyond every cut."""
    lm, h = body.landmarks, body.measurements.heights_m
    cut_heights = [y for y in (params.hem_y_m, params.waist_y_m, params.leg_hem_y_m) if y is not None]
    bottom = min(cut_heights) - 0.06
    top = (lm["neck_base"][1] + 0.12) if params.category not in BOTTOMS else max(cut_heights) + 0.08
    vlo, vhi = body.vertices.min(axis=0), body.vertices.max(axis=0)
    half_x = vhi[0] + 0.1 if params.category not in BOTTOMS else 0.42
    z_lo, z_hi = vlo[2] - 0.12, vhi[2] + 0.12
    if params.category in ("skirt", "dress"):
        cone = skirt_cone(params, body)
        ax, az = cone.semi_axes(np.array([bottom]))
        half_x = max(half_x, float(ax[0]) + 0.05)
        z_lo, z_hi = min(z_lo, cone.zc - float(az[0]) - 0.05), max(z_hi, cone.zc + float(az[0]) + 0.05)
    return np.array([-half_x, max(bottom, -0.05), z_lo]), np.array([half_x, top, z_hi])


def ease_at(params: TemplateParams, body: Body, points: np.ndarray) -> np.ndarray:
    """Ease [N] at each point: the fitted value at the top of the garment, widening to ``lower_ease_m`` below."""
    h = body.measurements.heights_m
    y = points[:, 1]
    if params.category in BOTTOMS:
        widen = 1.0 - _smoothstep(y, h["crotch"], h["waist"] - 0.02)
    else:
        widen = 1.0 - _smoothstep(y, h["hip"], h["chest"])
    ease = params.ease_m + (params.lower_ease_m - params.ease_m) * widen
    if params.category in ("trousers", "shorts", "jumpsuit"):
        # keep the inner thighs apart: less ease near the midline below the crotch
        inner_cap = np.maximum(0.006, 0.3 * np.abs(points[:, 0]))
        below = 1.0 - _smoothstep(y, h["crotch"] - 0.04, h["crotch"] + 0.03)
        ease = ease * (1 - below) + np.minimum(ease, inner_cap) * below
    return ease


def _section_extent(body: Body, y: float) -> tuple[float, float, float]:
    """Half-width in x, and the z range (min, max) of the body's central section at height y."""
    piece = central_component(section_components(body.vertices, body.faces, y))
    return float(np.abs(piece[:, 0]).max()), float(piece[:, 1].min()), float(piece[:, 1].max())


@dataclass(frozen=True)
class SkirtCone:
    """An elliptic cone hanging from the hips: semi-axes ``ax0``, ``az0`` at ``hip_y``, growing by ``flare`` (x)
    and 0.8 ``flare`` (z) per metre of drop."""

    hip_y: float
    zc: float
    ax0: float
    az0: float
    flare: float

    def semi_axes(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        drop = np.clip(self.hip_y - y, 0.0, None)
        return self.ax0 + self.flare * drop, self.az0 + 0.8 * self.flare * drop

    def distance(self, points: np.ndarray) -> np.ndarray:
        """Approximate signed distance [N]; the cone is capped at the hips (the body offset takes over above)."""
        ax, az = self.semi_axes(points[:, 1])
        radial = np.sqrt((points[:, 0] / ax) ** 2 + ((points[:, 2] - self.zc) / az) ** 2)
        return np.maximum((radial - 1.0) * np.minimum(ax, az), points[:, 1] - self.hip_y)


def skirt_cone(params: TemplateParams, body: Body) -> SkirtCone:
    """The cone for a skirt or dress, widened from the seed's flare until it holds the legs with ease to spare."""
    hip_y = body.measurements.heights_m["hip"]
    half_x, z_lo, z_hi = _section_extent(body, hip_y)
    zc = 0.5 * (z_lo + z_hi)
    ax0 = half_x + params.lower_ease_m
    az0 = 0.5 * (z_hi - z_lo) + params.lower_ease_m
    legs = body.vertices
    legs = legs[(legs[:, 1] < hip_y) & (legs[:, 1] > (params.hem_y_m or 0.0) - 0.05) & (np.abs(legs[:, 0]) < 0.32)]
    flare = params.flare
    for _ in range(60):
        cone = SkirtCone(hip_y=hip_y, zc=zc, ax0=ax0, az0=az0, flare=flare)
        ax, az = cone.semi_axes(legs[:, 1])
        inside = (legs[:, 0] / (ax - params.ease_m)) ** 2 + ((legs[:, 2] - zc) / (az - params.ease_m)) ** 2
        if np.all(inside <= 1.0):
            break
        flare += 0.01
    return cone


def _trouser_flares(params: TemplateParams, body: Body, points: np.ndarray) -> np.ndarray:
    """Approximate signed distance [N] to two cones widening below the knees (bootcut / wide legs)."""
    lm = body.landmarks
    knee_y = lm["knee_l"][1]
    out = np.full(len(points), np.inf)
    for side in "lr":
        knee, ankle = lm[f"knee_{side}"], lm[f"ankle_{side}"]
        axis = ankle - knee
        t = np.clip((points - knee) @ axis / (axis @ axis), 0.0, 1.2)
        centre = knee + t[:, None] * axis
        radial = np.linalg.norm((points - centre)[:, [0, 2]], axis=1)
        drop = np.clip(knee_y - points[:, 1], 0.0, None)
        limit = np.abs(centre[:, 0]) - 0.015
        radius = np.minimum(0.065 + params.ease_m + params.flare * drop, limit)
        out = np.minimum(out, np.maximum(radial - radius, points[:, 1] - knee_y))
    return out


def _grid_block(values: np.ndarray, i0: np.ndarray, i1: np.ndarray, spacing_m: float) -> np.ndarray:
    """values[i0:i1] per axis; beyond the grid, the edge value plus the distance to the grid (a lower bound
    of the true distance, which is all a far-away flare needs)."""
    index = [np.arange(i0[d], i1[d]) for d in range(3)]
    clipped = [np.clip(index[d], 0, values.shape[d] - 1) for d in range(3)]
    block = values[np.ix_(*clipped)].astype(np.float64)
    over = [((index[d] - clipped[d]) * spacing_m) ** 2 for d in range(3)]
    return block + np.sqrt(over[0][:, None, None] + over[1][None, :, None] + over[2][None, None, :])


def garment_field(params: TemplateParams, body: Body, blur_cells: float) -> GarmentField:
    """Sample the garment field on the body grid inside ``garment_box``."""
    grid = body.distance_grid()
    lo, hi = garment_box(params, body)
    i0 = np.floor((lo - grid.origin_m) / grid.spacing_m).astype(int)
    i1 = np.ceil((hi - grid.origin_m) / grid.spacing_m).astype(int) + 1
    distance = _grid_block(grid.values, i0, i1, grid.spacing_m)
    origin = grid.origin_m + i0 * grid.spacing_m
    axes = [origin[d] + grid.spacing_m * np.arange(distance.shape[d]) for d in range(3)]
    points = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    field = distance.reshape(-1) - ease_at(params, body, points)
    if params.category in ("skirt", "dress"):
        field = smooth_min(field, skirt_cone(params, body).distance(points), BLEND_M)
    if params.category in ("trousers", "jumpsuit") and params.flare > 0.005:
        field = smooth_min(field, _trouser_flares(params, body, points), BLEND_M)
    values = field.reshape(distance.shape)
    if blur_cells > 0:
        values = ndimage.gaussian_filter(values, blur_cells, mode="nearest")
    return GarmentField(values=values, origin_m=origin, spacing_m=grid.spacing_m)
