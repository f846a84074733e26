"""The garment's PBR material (glTF metallic-roughness) from its spec: colour and how rough the cloth looks."""

from __future__ import annotations

import re
from dataclasses import dataclass

from pipeline.parse.colors import srgb_to_linear
from pipeline.parse.spec import GarmentSpec

ROUGHNESS_BY_MATERIAL: dict[str, float] = {
    "silk": 0.35,
    "satin": 0.3,
    "leather": 0.45,
    "polyester": 0.6,
    "chiffon": 0.6,
    "lace": 0.75,
    "velvet": 0.8,
    "cotton": 0.85,
    "linen": 0.88,
    "knit": 0.9,
    "fleece": 0.95,
    "corduroy": 0.9,
    "denim": 0.92,
    "wool": 0.95,
}
"""glTF roughnessFactor per cloth: woven matte fibres scatter light (high), smooth filament weaves shine (low)."""


SHEEN_ROUGHNESS_BY_MATERIAL: dict[str, float] = {
    "velvet": 0.35,
    "fleece": 0.6,
    "knit": 0.7,
    "wool": 0.7,
    "corduroy": 0.5,
}
"""Pile and napped cloths glow at grazing angles (KHR_materials_sheen); a lower value is a tighter rim."""


@dataclass(frozen=True)
class GarmentMaterial:
    """A cloth material: base colour in both encodings (glTF wants linear, MTL files sRGB), roughness."""

    name: str
    base_color_srgb: tuple[float, float, float]
    base_color_linear: tuple[float, float, float]
    roughness: float
    metallic: float = 0.0
    sheen_roughness: float | None = None
    """KHR_materials_sheen roughness for pile cloths (velvet, fleece, knits); None: no sheen."""


def material_for(spec: GarmentSpec) -> GarmentMaterial:
    """The material a garment of this spec is exported with (its primary colour)."""
    srgb = spec.primary_srgb
    return GarmentMaterial(
        # OBJ/MTL names end at whitespace and are ASCII in practice.
        name=re.sub(r"[^0-9A-Za-z]+", "_", f"{spec.material} {spec.colors[0].name}").strip("_") or "garment",
        base_color_srgb=srgb,
        base_color_linear=srgb_to_linear(srgb),
        roughness=ROUGHNESS_BY_MATERIAL[spec.material],
        sheen_roughness=SHEEN_ROUGHNESS_BY_MATERIAL.get(spec.material),
    )
