"""The dressed surface: albedo, detail-perturbed normal and lit colour at any surface point.

Lighting is fixed in the world and two-sided (|n . l|), so a point has one colour from every camera: the views
are consistent by construction and view-independent Gaussians (SH degree 0) can reproduce them. The shading is
scaled so its median over the garment is 1: the garment's median colour is the colour the prompt named.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from pipeline.geometry.normals import tangent_frame
from pipeline.guidance.embedded.chart import GarmentFrame, Probe
from pipeline.guidance.embedded.details import (DetailLayers, DetailParams, detail_layers, has_sewn_buttons,
                                               sewn_button_paint)
from pipeline.guidance.embedded.materials import FABRICS, fabric_albedo_gain, fabric_height
from pipeline.guidance.embedded.palette import palette_linear
from pipeline.guidance.embedded.patterns import PATTERNS, PatternParams, pattern_weights
from pipeline.parse.colors import linear_to_srgb
from pipeline.parse.spec import GarmentSpec

LIGHT_DIRS = np.array([[0.35, 0.75, 0.55], [-0.6, 0.3, -0.5], [0.0, -0.4, 0.9]])
LIGHT_DIRS = LIGHT_DIRS / np.linalg.norm(LIGHT_DIRS, axis=1, keepdims=True)
LIGHT_GAINS = np.array([0.55, 0.25, 0.15])
AMBIENT = 0.45
SHEEN_DIR = LIGHT_DIRS[0]


@dataclass(frozen=True)
class SurfaceLook:
    """Everything seeded about one dressed garment."""

    spec: GarmentSpec
    frame: GarmentFrame
    pattern: PatternParams
    details: DetailParams
    seed: int
    shade_scale: float = 1.0
    print_chart: Any = None
    """Where the print is laid: a sewn garment's panel chart (pattern metres, on the grain), else ``frame``."""

    @classmethod
    def create(cls, spec: GarmentSpec, frame: GarmentFrame, seed: int, print_chart: Any = None) -> "SurfaceLook":
        rng = np.random.default_rng(seed)
        return cls(spec, frame, PatternParams.draw(rng, PATTERNS[spec.pattern][1]), DetailParams.draw(rng), seed,
                   print_chart=print_chart)


def albedo_linear(
    look: SurfaceLook, points: np.ndarray, footprint_m: np.ndarray, layers: DetailLayers | None = None
) -> np.ndarray:
    """``[N, 3]`` linear albedo: pattern over the palette, times the fabric's variation, under the details' paint."""
    chart = look.frame if look.print_chart is None else look.print_chart
    weights = pattern_weights(look.spec.pattern, chart, points, footprint_m, look.pattern)
    base = np.einsum("nk,kc->nc", weights, palette_linear(look.spec))
    gain = fabric_albedo_gain(look.spec.material, look.frame, points, footprint_m, look.seed)
    if layers is None:
        layers = detail_layers(look.frame, Probe(look.frame, points), look.spec, look.details,
                               has_sewn_buttons(look.print_chart))
    albedo = base * gain[:, None]
    w = layers.paint_weight[:, None]
    albedo = albedo * (1.0 - w) + layers.paint_linear * w
    if has_sewn_buttons(look.print_chart):  # over everything else, as the last detail's paint would be
        disc, colour = sewn_button_paint(look.print_chart, points, look.spec)
        albedo = albedo * (1.0 - disc[:, None]) + np.asarray(colour) * disc[:, None]
    return albedo


def surface_height(look: SurfaceLook, probe: Probe, footprint_m: np.ndarray) -> np.ndarray:
    """``[N]`` relief in metres along the normal: the details plus the fabric's weave."""
    layers = detail_layers(look.frame, probe, look.spec, look.details, has_sewn_buttons(look.print_chart))
    return layers.height_m + fabric_height(look.spec.material, look.frame, probe.points, footprint_m, look.seed)


def detail_normals(
    look: SurfaceLook, probe: Probe, normals: np.ndarray, footprint_m: np.ndarray, height_m: np.ndarray
) -> np.ndarray:
    """``[N, 3]`` unit normals bent by the relief: n - grad_tangent(h), by differences along two tangents.

    ``height_m`` is the relief at the probe's points. The difference step is the pixel footprint (at least
    1 mm), which also low-passes relief finer than a pixel.
    """
    step = np.maximum(np.asarray(footprint_m, dtype=np.float64) * np.ones(len(normals)), 0.001)
    bent = normals.copy()
    for tangent in tangent_frame(normals):
        shifted = surface_height(look, probe.shifted(step[:, None] * tangent), footprint_m)
        bent -= ((shifted - height_m) / step)[:, None] * tangent
    return bent / np.maximum(np.linalg.norm(bent, axis=-1, keepdims=True), 1e-9)


def shading(look: SurfaceLook, normals: np.ndarray) -> np.ndarray:
    """``[N]`` two-sided diffuse shading plus the fabric's sheen, scaled by ``look.shade_scale``."""
    # Elementwise products, not matmuls: BLAS threads on [N, 3] x [3, 3] cost more than the arithmetic.
    cosines = np.abs(np.einsum("nc,lc->nl", normals, LIGHT_DIRS))
    diffuse = AMBIENT + np.einsum("nl,l->n", cosines, LIGHT_GAINS)
    sheen = FABRICS[look.spec.material].sheen * np.abs(np.einsum("nc,c->n", normals, SHEEN_DIR)) ** 12
    return look.shade_scale * (diffuse + sheen)


def calibrated(look: SurfaceLook, template_normals: np.ndarray) -> SurfaceLook:
    """``look`` with its shading scaled so the median shade over the template's normals is 1."""
    raw = shading(replace(look, shade_scale=1.0), template_normals)
    return replace(look, shade_scale=float(1.0 / np.median(raw)))


def lit_srgb(look: SurfaceLook, points: np.ndarray, normals: np.ndarray, footprint_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lit colour ``[N, 3]`` (sRGB, [0, 1]) and detail normals ``[N, 3]`` at surface points."""
    probe = Probe(look.frame, points)
    layers = detail_layers(look.frame, probe, look.spec, look.details, has_sewn_buttons(look.print_chart))
    height = layers.height_m + fabric_height(look.spec.material, look.frame, points, footprint_m, look.seed)
    bent = detail_normals(look, probe, normals, footprint_m, height)
    colour = albedo_linear(look, points, footprint_m, layers) * shading(look, bent)[:, None]
    return linear_to_srgb(colour), bent
