"""The seed's variation and the lengths a garment is cut to: the spec's lengths turned into heights on a given
body (same seed, same numbers; another seed moves hems, ease, pleat counts, flare and sleeve ends)."""

from __future__ import annotations

import hashlib
from typing import TYPE_CHECKING

import numpy as np

from pipeline.parse.spec import GarmentSpec

if TYPE_CHECKING:
    from pipeline.body import Body

SLEEVE_FRACTION: dict[str, float] = {"cap": 0.17, "short": 0.36, "elbow": 0.56, "three_quarter": 0.78, "long": 0.97}
"""Sleeve end, as a fraction of the shoulder-to-wrist length measured along the arm from the shoulder joint."""


class SeedVariation:
    """Seeded, quasi-random choices: each named parameter walks its range by an irrational step per seed.

    A plain random draw can give two seeds nearly the same garment; stepping by sqrt(p) mod 1 (a different prime
    p per parameter) from a hashed start spreads consecutive seeds across every range, so seed 0 and seed 1
    always differ visibly, while the same seed always gives the same numbers.
    """

    def __init__(self, seed: int, category: str) -> None:
        self.seed = seed
        self.category = category

    def fraction(self, name: str) -> float:
        digest = hashlib.sha256(f"{self.category}|{name}".encode()).digest()
        start = int.from_bytes(digest[:8], "little") / 2.0**64
        prime = VARIATION_PRIMES[name]
        return float((start + self.seed * (np.sqrt(prime) % 1.0)) % 1.0)

    def uniform(self, name: str, lo: float, hi: float) -> float:
        return lo + (hi - lo) * self.fraction(name)


VARIATION_PRIMES = {
    "ease": 2,
    "widening": 3,
    "hem": 5,
    "leg_hem": 7,
    "sleeve": 11,
    "armhole": 13,
    "strap": 17,
    "waist": 19,
    "neck_drop": 23,
    "neck_width": 29,
    "flare": 31,
    "hem_tilt": 37,
    "pleats": 41,
    "intake": 43,
    "gather": 61,
    # tops' components (pipeline.pattern.design, pipeline.pattern.library.hoods)
    "buttons": 47,
    "hood_height": 53,
    "hood_depth": 59,
    # lapels and their fall collar (pipeline.pattern.library.lapels)
    "lapel_break": 67,
    "gorge": 71,
    "lapel_width": 73,
    "collar_height": 79,
    # a belt (pipeline.pattern.library.belt)
    "belt_width": 83,
}


def top_hem_y(spec: GarmentSpec, body: Body, rng: "SeedVariation") -> float:
    h = body.measurements.heights_m
    by_length = {
        "cropped": h["waist"] + 0.07,
        "waist": h["waist"] - 0.01,
        "hip": h["hip"] + 0.02,
    }
    # tunic lengths for tops are capped above the crotch: below it a top would have to split into legs
    y = by_length.get(spec.length, h["crotch"] + 0.05)
    return float(max(y + rng.uniform("hem", -0.03, 0.03), h["crotch"] + 0.04))


def skirt_hem_y(spec: GarmentSpec, body: Body, rng: "SeedVariation") -> float:
    h = body.measurements.heights_m
    knee, ankle, crotch = h["knee"], h["ankle"], h["crotch"]
    by_length = {
        "cropped": crotch - 0.06,
        "waist": crotch - 0.06,
        "hip": crotch - 0.06,
        "mini": crotch - 0.09,
        "above_knee": knee + 0.11,
        "knee": knee,
        "midi": 0.5 * (knee + ankle),
        "ankle": ankle + 0.05,
        "floor": 0.045,
    }
    return float(max(by_length[spec.length] + rng.uniform("hem", -0.025, 0.025), 0.035))


def leg_hem_y(spec: GarmentSpec, body: Body, rng: "SeedVariation") -> float:
    h = body.measurements.heights_m
    knee, ankle, crotch = h["knee"], h["ankle"], h["crotch"]
    if spec.category == "shorts":
        by_length = {"mini": crotch - 0.07, "above_knee": knee + 0.12, "knee": knee + 0.03}
        y = by_length.get(spec.length, crotch - 0.12)
    else:
        by_length = {"knee": knee, "midi": 0.5 * (knee + ankle), "above_knee": knee + 0.1}
        y = by_length.get(spec.length, ankle + 0.035)
    return float(max(y + rng.uniform("leg_hem", -0.02, 0.02), ankle + 0.02))
