"""What a template is made of: the spec's category, lengths and fit turned into metres on a given body, with the
seed's variation (same seed, same numbers; another seed moves hems, ease, necklines, flare and sleeve ends)."""

from __future__ import annotations

import dataclasses
import hashlib
from dataclasses import dataclass

import numpy as np

from pipeline.body import Body
from pipeline.parse.spec import GarmentSpec
from pipeline.presets import TemplateConfig

TOPS = ("t-shirt", "long-sleeve shirt", "tank top", "hoodie")
BOTTOMS = ("skirt", "trousers", "shorts")

OPENINGS: dict[str, tuple[str, ...]] = {
    "t-shirt": ("neck", "arm_l", "arm_r", "hem"),
    "long-sleeve shirt": ("neck", "arm_l", "arm_r", "hem"),
    "tank top": ("neck", "arm_l", "arm_r", "hem"),
    "hoodie": ("neck", "arm_l", "arm_r", "hem"),
    "dress": ("neck", "arm_l", "arm_r", "hem"),
    "skirt": ("waist", "hem"),
    "trousers": ("waist", "leg_l", "leg_r"),
    "shorts": ("waist", "leg_l", "leg_r"),
    "jumpsuit": ("neck", "arm_l", "arm_r", "leg_l", "leg_r"),
}
"""The openings (boundary loops) each category's template has. ``arm_l`` / ``leg_l`` are on the garment's own
left, the +X side of a body facing +Z."""

SLEEVE_FRACTION: dict[str, float] = {"cap": 0.17, "short": 0.36, "elbow": 0.56, "three_quarter": 0.78, "long": 0.97}
"""Sleeve end, as a fraction of the shoulder-to-wrist length measured along the arm from the shoulder joint."""

MIN_STRAP_X_M = 0.12
"""The armhole plane stays this far from the midline at neck-base height, so the shoulder straps survive."""


@dataclass(frozen=True)
class TemplateParams:
    """Every number that shapes one template, in metres on the body it was derived for."""

    category: str
    ease_m: float
    """Body-to-garment gap at the fitted zones (shoulders for tops, waist for bottoms)."""
    lower_ease_m: float
    """Gap at the hem of tops / below the hips (loose tops widen downwards)."""
    sleeve_end_m: float | None
    """Distance along the arm from the shoulder joint where the sleeve ends; None: sleeveless (armholes)."""
    armhole_x_m: float
    """Armhole plane's offset from the body midline at armpit height."""
    strap_tilt: float
    """How far the armhole plane leans in towards the neck (0 = vertical; larger = narrower straps)."""
    neck_drop_m: float
    """How far the front of the neckline dips below the back neck point."""
    neck_width_m: float
    """Half-width of the neckline scoop."""
    hem_y_m: float | None
    """Height of the hem of tops, dresses and skirts."""
    waist_y_m: float | None
    """Height of the waistband of skirts, trousers and shorts."""
    leg_hem_y_m: float | None
    """Height of the leg openings of trousers, shorts and jumpsuits."""
    flare: float
    """Skirt widening (m of radius per m of drop below the hips) or trouser leg widening below the knee."""
    hem_tilt_m: float
    """High-low hem: how much higher the front hem is than the back."""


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


def _sleeve(spec: GarmentSpec) -> str:
    if spec.category in ("skirt", "trousers", "shorts"):
        return "none"
    if spec.category == "tank top":
        return "none"
    return spec.sleeve_length


def _top_hem_y(spec: GarmentSpec, body: Body, rng: "SeedVariation") -> float:
    h = body.measurements.heights_m
    by_length = {
        "cropped": h["waist"] + 0.07,
        "waist": h["waist"] - 0.01,
        "hip": h["hip"] + 0.02,
    }
    # tunic lengths for tops are capped above the crotch: below it a top would have to split into legs
    y = by_length.get(spec.length, h["crotch"] + 0.05)
    return float(max(y + rng.uniform("hem", -0.03, 0.03), h["crotch"] + 0.04))


def _skirt_hem_y(spec: GarmentSpec, body: Body, rng: "SeedVariation") -> float:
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


def _leg_hem_y(spec: GarmentSpec, body: Body, rng: "SeedVariation") -> float:
    h = body.measurements.heights_m
    knee, ankle, crotch = h["knee"], h["ankle"], h["crotch"]
    if spec.category == "shorts":
        by_length = {"mini": crotch - 0.07, "above_knee": knee + 0.12, "knee": knee + 0.03}
        y = by_length.get(spec.length, crotch - 0.12)
    else:
        by_length = {"knee": knee, "midi": 0.5 * (knee + ankle), "above_knee": knee + 0.1}
        y = by_length.get(spec.length, ankle + 0.035)
    return float(max(y + rng.uniform("leg_hem", -0.02, 0.02), ankle + 0.02))


def derive_params(spec: GarmentSpec, body: Body, seed: int, config: TemplateConfig) -> TemplateParams:
    """Turn the spec into metres on ``body``; ``seed`` drives the variation."""
    rng = SeedVariation(seed, spec.category)
    h = body.measurements.heights_m
    fit_index = {"tight": 0, "regular": 1, "loose": 2}[spec.fit]
    ease = config.ease_m[fit_index] * (1.0 + rng.uniform("ease", -config.ease_jitter, config.ease_jitter))
    widening = {"tight": 0.3, "regular": 0.8, "loose": 1.2}[spec.fit]
    lower_ease = ease * (1.0 + rng.uniform("widening", 0.0, widening))
    if spec.category == "hoodie":
        ease, lower_ease = max(ease, config.ease_m[1]), max(lower_ease, config.ease_m[2])

    sleeve = _sleeve(spec)
    arm_len = body.measurements.arm_length_m
    sleeve_end = None
    if sleeve != "none" and spec.category not in BOTTOMS:
        sleeve_end = float(arm_len * SLEEVE_FRACTION[sleeve] + rng.uniform("sleeve", -0.02, 0.02))
        sleeve_end = min(sleeve_end, arm_len * 0.98)

    armhole_x = 0.0  # set below, once the ease profile it must clear is known
    strap_tilt = 0.0

    hem_y = waist_y = leg_y = None
    category = spec.category
    if category in TOPS:
        hem_y = _top_hem_y(spec, body, rng)
    if category in ("dress", "skirt"):
        hem_y = _skirt_hem_y(spec, body, rng)
    if category in BOTTOMS:
        waist_y = float(h["waist"] + rng.uniform("waist", -0.05, 0.01))
    if category in ("trousers", "shorts", "jumpsuit"):
        leg_y = _leg_hem_y(spec, body, rng)

    flare_range = {"tight": (0.02, 0.1), "regular": (0.08, 0.25), "loose": (0.2, 0.45)}[spec.fit]
    if category in ("trousers", "jumpsuit"):
        flare_range = {"tight": (0.0, 0.03), "regular": (0.0, 0.08), "loose": (0.05, 0.15)}[spec.fit]
    if category == "shorts":
        flare_range = (0.0, 0.05)
    params = TemplateParams(
        category=category,
        ease_m=float(ease),
        lower_ease_m=float(lower_ease),
        sleeve_end_m=sleeve_end,
        armhole_x_m=float(armhole_x),
        strap_tilt=strap_tilt,
        neck_drop_m=float(rng.uniform("neck_drop", 0.035, 0.09)),
        neck_width_m=float(rng.uniform("neck_width", 0.06, 0.1)),
        hem_y_m=hem_y,
        waist_y_m=waist_y,
        leg_hem_y_m=leg_y,
        flare=float(rng.uniform("flare", *flare_range)),
        hem_tilt_m=float(rng.uniform("hem_tilt", -0.01, 0.04)) if category in ("dress", "skirt") else 0.0,
    )
    # the armhole plane must pass outside the torso (with its ease) everywhere from the hem up to the armpits,
    # or the cut that frees the arm would take the torso's side with it
    armhole_x = _torso_clearance_x(params, body) + 0.012 + rng.uniform("armhole", 0.0, 0.012)
    strap_tilt = 0.0
    if sleeve == "none":
        # lean the armholes in for narrower straps, but keep the strap's inner edge clear of the neckline
        rise_m = body.landmarks["neck_base"][1] - h["armpit"]
        widest_tilt = max(0.0, (armhole_x - MIN_STRAP_X_M) / rise_m)
        strap_tilt = min(float(rng.uniform("strap", 0.15, 0.45)), widest_tilt)
    return dataclasses.replace(params, armhole_x_m=float(armhole_x), strap_tilt=float(strap_tilt))


def _torso_clearance_x(params: TemplateParams, body: Body) -> float:
    """Largest |x| of the garment's torso surface (body half-width plus local ease) from the hem (or a little
    below the waist) up to the armpits."""
    from pipeline.body.sections import central_component, section_components
    from pipeline.template.field import ease_at

    h = body.measurements.heights_m
    low = max(params.hem_y_m if params.hem_y_m is not None else 0.0, h["waist"] - 0.1)
    widest = 0.0
    for y in np.linspace(low, h["armpit"] - 0.01, 10):
        piece = central_component(section_components(body.vertices, body.faces, float(y)))
        if piece is None:
            continue
        half_width = float(np.abs(piece[:, 0]).max())
        point = np.array([[half_width, float(y), 0.0]])
        widest = max(widest, half_width + float(ease_at(params, body, point)[0]))
    return widest
