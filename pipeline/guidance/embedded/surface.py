"""The dressed surface: albedo, detail-perturbed normal and lit colour at any surface point.

Lighting is fixed in the world and two-sided (|n . l|), so a point has one colour from every camera: the views
are consistent by construction and view-independent Gaussians (SH degree 0) can reproduce them. The shading is
scaled so its median over the garment is 1: the garment's median colour is the colour the prompt named.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.guidance.embedded.chart import GarmentFrame, Probe
from pipeline.guidance.embedded.details import DetailParams, detail_layers
from pipeline.guidance.embedded.materials import FABRICS, fabric_albedo_gain, fabric_height
from pipeline.guidance.embedded.palette import linear_to_srgb, palette_linear
from pipeline.guidance.embedded.patterns import PATTERNS, PatternParams, pattern_weights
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

    @classmethod
    def create(cls, spec: GarmentSpec, frame: GarmentFrame, seed: int) -> "SurfaceLook":
        rng = np.random.default_rng(seed)
        return cls(spec, frame, PatternParams.draw(rng, PATTERNS[spec.pattern][1]), DetailParams.draw(rng), seed)


def albedo_linear(look: SurfaceLook, points: np.ndarray, footprint_m: np.ndarray) -> np.ndarray:
    """``[N, 3]`` linear albedo: pattern over the palette, times the fabric's variation, under the details' paint."""
    weights = pattern_weights(look.spec.pattern, look.frame, points, footprint_m, look.pattern)
    base = weights @ palette_linear(look.spec)
    gain = fabric_albedo_gain(look.spec.material, look.frame, points, footprint_m, look.seed)
    layers = detail_layers(look.frame, Probe(look.frame, points), look.spec, look.details)
    albedo = base * gain[:, None]
    w = layers.paint_weight[:, None]
    return albedo * (1.0 - w) + layers.paint_linear * w


def surface_height(look: SurfaceLook, probe: Probe, footprint_m: np.ndarray) -> np.ndarray:
    """``[N]`` relief in metres along the normal: the details plus the fabric's weave."""
    layers = detail_layers(look.frame, probe, look.spec, look.details)
    return layers.height_m + fabric_height(look.spec.material, look.frame, probe.points, footprint_m, look.seed)


def detail_normals(look: SurfaceLook, points: np.ndarray, normals: np.ndarray, footprint_m: np.ndarray) -> np.ndarray:
    """``[N, 3]`` unit normals bent by the relief: n - grad_tangent(h), by central differences.

    The difference step is the pixel footprint (at least 1 mm), which also low-passes relief finer than a pixel.
    """
    step = np.maximum(np.asarray(footprint_m, dtype=np.float64) * np.ones(len(points)), 0.001)
    grad = np.zeros_like(points)
    probe = Probe(look.frame, points)
    for axis in range(3):
        offset = np.zeros(3)
        offset[axis] = 1.0
        delta = step[:, None] * offset
        hi = surface_height(look, probe.shifted(delta), footprint_m)
        lo = surface_height(look, probe.shifted(-delta), footprint_m)
        grad[:, axis] = (hi - lo) / (2.0 * step)
    tangential = grad - (grad * normals).sum(-1, keepdims=True) * normals
    bent = normals - tangential
    return bent / np.maximum(np.linalg.norm(bent, axis=-1, keepdims=True), 1e-9)


def shading(look: SurfaceLook, normals: np.ndarray) -> np.ndarray:
    """``[N]`` two-sided diffuse shading plus the fabric's sheen, scaled by ``look.shade_scale``."""
    diffuse = AMBIENT + np.abs(normals @ LIGHT_DIRS.T) @ LIGHT_GAINS
    sheen = FABRICS[look.spec.material].sheen * np.abs(normals @ SHEEN_DIR) ** 12
    return look.shade_scale * (diffuse + sheen)


def calibrated(look: SurfaceLook, template_normals: np.ndarray) -> SurfaceLook:
    """``look`` with its shading scaled so the median shade over the template's normals is 1."""
    raw = shading(SurfaceLook(look.spec, look.frame, look.pattern, look.details, look.seed, 1.0), template_normals)
    return SurfaceLook(look.spec, look.frame, look.pattern, look.details, look.seed, float(1.0 / np.median(raw)))


def lit_srgb(look: SurfaceLook, points: np.ndarray, normals: np.ndarray, footprint_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lit colour ``[N, 3]`` (sRGB, [0, 1]) and detail normals ``[N, 3]`` at surface points."""
    bent = detail_normals(look, points, normals, footprint_m)
    colour = albedo_linear(look, points, footprint_m) * shading(look, bent)[:, None]
    return linear_to_srgb(colour), bent
