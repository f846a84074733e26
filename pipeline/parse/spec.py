"""GarmentSpec: how a prompt was read. Serialised as spec.json; every later stage reads it.

The vocabularies below are the contract between the parser and the stages that use the spec (templates,
guidance, texture). A stage must handle every value listed here.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from typing import Any

from pipeline.errors import InvalidInput

CATEGORIES: tuple[str, ...] = (
    "t-shirt",
    "long-sleeve shirt",
    "tank top",
    "hoodie",
    "dress",
    "skirt",
    "trousers",
    "shorts",
    "jumpsuit",
)
"""Garment categories the product makes. A hoodie is a long-sleeved top whose hood comes as a detail."""

SLEEVE_LENGTHS: tuple[str, ...] = ("none", "cap", "short", "elbow", "three_quarter", "long")
"""``none`` = sleeveless (armholes only). Bottoms (skirt, trousers, shorts) always carry ``none``."""

GARMENT_LENGTHS: tuple[str, ...] = (
    "cropped",  # tops: above the navel
    "waist",  # tops: at the natural waist
    "hip",  # tops: the usual shirt length
    "mini",  # skirts/dresses/shorts: upper thigh
    "above_knee",
    "knee",
    "midi",  # mid-calf
    "ankle",
    "floor",
)
"""Where the hem (or, for trousers / shorts / jumpsuits, the leg openings) ends."""

FITS: tuple[str, ...] = ("tight", "regular", "loose")

MATERIALS: tuple[str, ...] = (
    "cotton",
    "denim",
    "knit",
    "silk",
    "satin",
    "linen",
    "wool",
    "leather",
    "lace",
    "corduroy",
    "polyester",
    "velvet",
    "chiffon",
    "fleece",
)

PATTERNS: tuple[str, ...] = ("solid", "stripes", "plaid", "checks", "polka dots", "floral", "camouflage")

DETAILS: tuple[str, ...] = (
    "pockets",
    "pleats",
    "ruffles",
    "buttons",
    "zipper",
    "hood",
    "collar",
    "belt",
    "straps",
    "cuffs",
    "waistband",
    "seams",
    "lace trim",
)


@dataclass(frozen=True)
class NamedColor:
    """A colour as the prompt named it, with its sRGB value (0..1 per channel, gamma-encoded)."""

    name: str
    srgb: tuple[float, float, float]

    def __post_init__(self) -> None:
        if len(self.srgb) != 3 or not all(0.0 <= c <= 1.0 for c in self.srgb):
            raise InvalidInput(f"colors.srgb: expected three values in [0, 1], got {self.srgb!r}", field="colors")


@dataclass(frozen=True)
class GarmentSpec:
    """The garment the prompt asks for. ``colors[0]`` is the main colour; more colours feed the pattern."""

    prompt: str
    category: str
    colors: tuple[NamedColor, ...]
    material: str
    pattern: str
    details: tuple[str, ...]
    sleeve_length: str
    length: str
    fit: str
    color_given: bool = True
    """False when the prompt named no colour and ``colors`` holds the category's default."""
    notes: tuple[str, ...] = field(default_factory=tuple)
    """What the parser guessed or ignored, in words a user can read (shown in spec.json)."""

    def __post_init__(self) -> None:
        _check_in("category", self.category, CATEGORIES)
        _check_in("material", self.material, MATERIALS)
        _check_in("pattern", self.pattern, PATTERNS)
        _check_in("sleeve_length", self.sleeve_length, SLEEVE_LENGTHS)
        _check_in("length", self.length, GARMENT_LENGTHS)
        _check_in("fit", self.fit, FITS)
        for detail in self.details:
            _check_in("details", detail, DETAILS)
        if not self.colors:
            raise InvalidInput("colors: expected at least one colour", field="colors")

    @property
    def primary_srgb(self) -> tuple[float, float, float]:
        return self.colors[0].srgb

    def to_dict(self) -> dict[str, Any]:
        data = asdict(self)
        data["colors"] = [{"name": c.name, "srgb": list(c.srgb)} for c in self.colors]
        data["details"] = list(self.details)
        data["notes"] = list(self.notes)
        return data

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2, ensure_ascii=False) + "\n"

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "GarmentSpec":
        return cls(
            prompt=data["prompt"],
            category=data["category"],
            colors=tuple(NamedColor(c["name"], tuple(c["srgb"])) for c in data["colors"]),
            material=data["material"],
            pattern=data["pattern"],
            details=tuple(data.get("details", ())),
            sleeve_length=data["sleeve_length"],
            length=data["length"],
            fit=data["fit"],
            color_given=data.get("color_given", True),
            notes=tuple(data.get("notes", ())),
        )

    @classmethod
    def from_json(cls, text: str) -> "GarmentSpec":
        return cls.from_dict(json.loads(text))


def _check_in(field_name: str, value: str, allowed: tuple[str, ...]) -> None:
    if value not in allowed:
        raise InvalidInput(
            f"{field_name}: unknown value {value!r}; expected one of {', '.join(allowed)}", field=field_name
        )
