"""Printed and woven patterns as palette weights over the garment chart ``(u, v)`` in metres.

Each pattern returns ``[N, 3]`` weights over (main, second, accent) summing to 1, with the main colour covering
more than half of the garment, so the garment reads as the colour the prompt named. Edges are softened over the
pixel footprint so the targets do not alias.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from pipeline.guidance.embedded.chart import GarmentFrame
from pipeline.guidance.embedded.noise import fbm


@dataclass(frozen=True)
class PatternParams:
    """Seeded choices of one pattern instance (scale and phase vary by seed)."""

    period_m: float
    phase_u: float
    phase_v: float
    seed: int

    @classmethod
    def draw(cls, rng: np.random.Generator, base_period_m: float) -> "PatternParams":
        return cls(base_period_m * rng.uniform(0.8, 1.25), rng.uniform(), rng.uniform(), int(rng.integers(1 << 30)))


def _band(coord: np.ndarray, period: float, phase: float, duty: float, soft: np.ndarray) -> np.ndarray:
    """1 inside a band of width ``duty * period`` repeating every ``period``, ramped over ``soft`` metres."""
    x = np.mod(coord / period + phase, 1.0) * period  # position within the period
    width = duty * period
    edge = np.minimum(x, width - x)  # signed distance inside the band (negative outside near its ends)
    edge = np.where(x > width, -np.minimum(x - width, period - x), edge)
    return np.clip(0.5 + edge / np.maximum(soft, 1e-6), 0.0, 1.0)


def _weights(second: np.ndarray, accent: np.ndarray | None = None) -> np.ndarray:
    accent = np.zeros_like(second) if accent is None else accent
    second = second * (1.0 - accent)
    return np.stack([1.0 - second - accent, second, accent], axis=-1)


def solid(frame, u, v, points, soft, p):
    return _weights(np.zeros_like(u))


def stripes(frame, u, v, points, soft, p):
    """Horizontal stripes (second colour 30% of each period)."""
    return _weights(_band(v, p.period_m, p.phase_v, 0.3, soft))


def checks(frame, u, v, points, soft, p):
    """Gingham: bands in both directions, their crossings in the accent colour."""
    period_u = frame.snap_period(p.period_m)
    bu = _band(u, period_u, p.phase_u, 0.12, soft)
    bv = _band(v, p.period_m, p.phase_v, 0.12, soft)
    return _weights(bu + bv - 2.0 * bu * bv, bu * bv)


def plaid(frame, u, v, points, soft, p):
    """Tartan: a wide band and a thin accent line in each direction, at a large sett."""
    sett = 2.5 * p.period_m
    sett_u = frame.snap_period(sett)
    wide = np.maximum(_band(u, sett_u, p.phase_u, 0.12, soft), _band(v, sett, p.phase_v, 0.12, soft))
    thin = np.maximum(_band(u, sett_u, p.phase_u + 0.5, 0.05, soft), _band(v, sett, p.phase_v + 0.5, 0.05, soft))
    return _weights(wide * (1.0 - thin), thin)


def _cells(u, v, frame, period):
    """Integer cell and position within it on a square grid that wraps round the chart."""
    pu = frame.snap_period(period)
    cu, cv = np.floor(u / pu), np.floor(v / period)
    return cu, cv, (u / pu - cu) * pu, (v / period - cv) * period, pu


def _cell_jitter(cu, cv, seed, repeats):
    cu = np.mod(cu, repeats)
    h = (cu.astype(np.int64) * 92837111) ^ (cv.astype(np.int64) * 689287499) ^ np.int64(seed)
    h = (h ^ (h >> 15)) * np.int64(2246822519 % (2**31))
    return (h & 0xFFFF) / 65535.0, ((h >> 16) & 0xFFFF) / 65535.0


def polka_dots(frame, u, v, points, soft, p):
    """Round dots on a staggered grid, radius a quarter of the spacing (about 20% coverage)."""
    period = p.period_m
    pu = frame.snap_period(period)
    row = np.floor(v / period + p.phase_v)
    shifted_u = u + 0.5 * pu * np.mod(row, 2)
    du = np.mod(shifted_u / pu + p.phase_u, 1.0) - 0.5
    dv = np.mod(v / period + p.phase_v, 1.0) - 0.5
    dist = np.hypot(du * pu, dv * period)
    return _weights(np.clip(0.5 + (0.25 * period - dist) / np.maximum(soft, 1e-6), 0.0, 1.0))


def floral(frame, u, v, points, soft, p):
    """Five-petal flowers at jittered grid spots, centres in the accent colour."""
    period = 1.6 * p.period_m
    cu, cv, x, y, pu = _cells(u + p.phase_u * period, v + p.phase_v * period, frame, period)
    repeats = int(round(frame.circumference_m / pu))
    jx, jy = _cell_jitter(cu, cv, p.seed, repeats)
    dx, dy = x - (0.3 + 0.4 * jx) * pu, y - (0.3 + 0.4 * jy) * period
    r, ang = np.hypot(dx, dy), np.arctan2(dy, dx) + 6.28 * jx
    petal_r = 0.26 * period * (0.55 + 0.45 * np.abs(np.cos(2.5 * ang)))
    petals = np.clip(0.5 + (petal_r - r) / np.maximum(soft, 1e-6), 0.0, 1.0)
    centre = np.clip(0.5 + (0.07 * period - r) / np.maximum(soft, 1e-6), 0.0, 1.0)
    return _weights(petals, centre)


def camouflage(frame, u, v, points, soft, p):
    """Blotches from two noise fields: second colour and accent each over about a fifth of the garment."""
    n1 = fbm(points, 0.9 * p.period_m * 2.0, p.seed, 3, soft)
    n2 = fbm(points + 3.1, 0.9 * p.period_m * 1.6, p.seed + 7, 3, soft)
    width = np.maximum(soft / p.period_m, 0.02)
    second = np.clip(0.5 + (n1 - 0.22) / width, 0.0, 1.0)
    accent = np.clip(0.5 + (n2 - 0.25) / width, 0.0, 1.0)
    return _weights(second, accent)


PatternFn = Callable[..., np.ndarray]
PATTERNS: dict[str, tuple[PatternFn, float]] = {
    "solid": (solid, 0.05),
    "stripes": (stripes, 0.05),
    "checks": (checks, 0.06),
    "plaid": (plaid, 0.045),
    "polka dots": (polka_dots, 0.045),
    "floral": (floral, 0.05),
    "camouflage": (camouflage, 0.06),
}
"""Pattern name -> (weights function, base period in metres)."""


PRINT_EDGE_M = 0.008
"""Softest edge of a print, in metres: ink and weave blur a few millimetres, and Gaussians (millimetres wide)
can reproduce such an edge; on coarser pixels the pixel footprint softens it further."""


def pattern_weights(
    name: str, frame: GarmentFrame, points: np.ndarray, footprint_m: np.ndarray, params: PatternParams
) -> np.ndarray:
    """``[N, 3]`` palette weights of pattern ``name`` at ``points [N, 3]``."""
    fn, _ = PATTERNS[name]
    u, v = frame.uv(points)
    soft = np.maximum(np.asarray(footprint_m, dtype=np.float64) * np.ones(len(points)), PRINT_EDGE_M)
    return np.clip(fn(frame, u, v, points, soft, params), 0.0, 1.0)
