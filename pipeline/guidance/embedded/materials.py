"""Fabric look per material: albedo variation, fine relief and a sheen, all functions of the surface point.

Albedo variation is multiplicative around 1 (the median stays the named colour). Relief is a height field in
metres; weaves finer than the pixel footprint fade out instead of aliasing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.guidance.embedded.chart import GarmentFrame
from pipeline.guidance.embedded.noise import band_limit, fbm


@dataclass(frozen=True)
class Fabric:
    """How one material looks: ``weave`` names the structure, the rest scale it."""

    weave: str
    period_m: float
    relief_m: float
    albedo_var: float
    sheen: float
    mottle_cell_m: float = 0.03


FABRICS: dict[str, Fabric] = {
    "cotton": Fabric("plain", 0.002, 0.0002, 0.05, 0.0),
    "denim": Fabric("twill", 0.004, 0.0004, 0.16, 0.0, 0.05),
    "knit": Fabric("rib", 0.006, 0.0008, 0.08, 0.0),
    "silk": Fabric("smooth", 0.0, 0.0, 0.02, 0.35),
    "satin": Fabric("smooth", 0.0, 0.0, 0.02, 0.45),
    "linen": Fabric("slub", 0.003, 0.0003, 0.10, 0.0),
    "wool": Fabric("fuzz", 0.004, 0.0004, 0.08, 0.0),
    "leather": Fabric("grain", 0.006, 0.0003, 0.07, 0.25, 0.02),
    "lace": Fabric("mesh", 0.012, 0.0004, 0.22, 0.0),
    "corduroy": Fabric("wale", 0.005, 0.0010, 0.10, 0.05),
    "polyester": Fabric("plain", 0.002, 0.0001, 0.03, 0.12),
    "velvet": Fabric("fuzz", 0.002, 0.0002, 0.10, 0.20),
    "chiffon": Fabric("smooth", 0.0, 0.0, 0.03, 0.08),
    "fleece": Fabric("fuzz", 0.006, 0.0005, 0.09, 0.0),
}


def _weave(fabric: Fabric, u: np.ndarray, v: np.ndarray, points: np.ndarray, foot: np.ndarray, seed: int) -> np.ndarray:
    """Unit-amplitude weave structure in [-1, 1], faded where it is finer than the pixels."""
    p = fabric.period_m
    if fabric.weave == "smooth" or p <= 0:
        return np.zeros(len(u))
    fade = band_limit(p, foot)
    if fabric.weave == "twill":
        wave = np.sin(2 * np.pi * (u + v) / p)  # diagonal wales of a twill weave
    elif fabric.weave == "rib":
        wave = np.sin(2 * np.pi * u / p) * (0.7 + 0.3 * np.sin(2 * np.pi * v / (1.5 * p)))
    elif fabric.weave == "wale":
        wave = np.abs(np.sin(np.pi * u / p)) * 2.0 - 1.0
    elif fabric.weave == "mesh":
        wave = np.sin(2 * np.pi * u / p) * np.sin(2 * np.pi * v / p)
    elif fabric.weave == "slub":
        wave = np.sin(2 * np.pi * v / p) * (0.5 + 0.5 * fbm(points * np.array([4.0, 0.5, 4.0]), 0.05, seed, 2, foot))
    else:  # plain, fuzz, grain: irregular
        return fbm(points, 2.0 * p, seed, 2, foot)
    return fade * wave


def fabric_albedo_gain(
    material: str, frame: GarmentFrame, points: np.ndarray, footprint_m: np.ndarray, seed: int
) -> np.ndarray:
    """``[N]`` multiplicative albedo variation around 1 (mottling at a few centimetres, plus the weave)."""
    fabric = FABRICS[material]
    u, v = frame.uv(points)
    mottle = fbm(points, fabric.mottle_cell_m, seed + 11, 3, footprint_m)
    weave = _weave(fabric, u, v, points, footprint_m, seed)
    return 1.0 + fabric.albedo_var * (0.7 * mottle + 0.3 * weave)


def fabric_height(
    material: str, frame: GarmentFrame, points: np.ndarray, footprint_m: np.ndarray, seed: int
) -> np.ndarray:
    """``[N]`` fine relief height in metres (the weave), zero for smooth fabrics."""
    fabric = FABRICS[material]
    u, v = frame.uv(points)
    return fabric.relief_m * _weave(fabric, u, v, points, footprint_m, seed)
