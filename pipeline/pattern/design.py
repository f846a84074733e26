"""The design: what the prompt asks of the garment's construction (kind, components and their parameters), read
from the spec and the prompt's words, with the seed's variation. The cut (metres on a body) comes from it in
``pipeline.pattern.cut``; spec.json keeps the design as ``design``.
"""

from __future__ import annotations

import re
from dataclasses import asdict, dataclass, field

from pipeline.parse.spec import GarmentSpec
from pipeline.template.params import SeedVariation

KINDS: tuple[str, ...] = (
    "t-shirt", "long-sleeve shirt", "tank top", "sweatshirt", "hoodie", "cardigan", "jacket", "coat",
    "dress", "sleeveless dress", "pleated skirt", "a-line skirt", "pencil skirt",
    "trousers", "wide-leg trousers", "slim trousers", "flared trousers", "shorts",
    "jeans", "cargo trousers",
)
"""Garment kinds the pattern library sews. Jumpsuits are not sewn yet (they keep the distance-field template)."""

KIND_EXAMPLES: dict[str, str] = {
    "t-shirt": "a white cotton t-shirt",
    "long-sleeve shirt": "a grey long-sleeve shirt",
    "tank top": "a black tank top",
    "sweatshirt": "a green sweatshirt",
    "hoodie": "a navy hoodie",
    "cardigan": "a beige knit cardigan",
    "jacket": "a denim jacket",
    "coat": "a long wool coat",
    "dress": "a blue summer dress with short sleeves",
    "sleeveless dress": "a sleeveless red dress",
    "pleated skirt": "a red denim mini skirt with pleats",
    "a-line skirt": "a flared a-line skirt",
    "pencil skirt": "a tight black pencil skirt",
    "trousers": "a pair of khaki trousers",
    "wide-leg trousers": "wide-leg linen trousers",
    "slim trousers": "slim black trousers",
    "flared trousers": "flared trousers",
    "shorts": "denim shorts",
    "jeans": "a pair of blue jeans",
    "cargo trousers": "olive cargo trousers",
}
"""One prompt per kind that the parser and the design read as that kind (tests and bench.template_sewn)."""

NECKLINES = ("crew", "v", "scoop", "square", "boat")
SKIRT_SHAPES = ("straight", "a_line", "pleated")
LEG_SHAPES = ("slim", "straight", "wide", "flared")

_WORDS = {
    "cardigan": r"\bcardigans?\b",
    "jacket": r"\b(jacket|blazer|bomber)s?\b",
    "coat": r"\b(coat|overcoat|trench|parka)s?\b",
    "sweatshirt": r"\b(sweatshirt|sweater|jumper|pullover|crewneck)s?\b",
    "v": r"\bv[- ]?necks?\b",
    "scoop": r"\bscoop",
    "square": r"\bsquare[- ]?neck",
    "boat": r"\b(boat|bateau)[- ]?neck",
    "open_front": r"\bopen[- ]front\b",
    "box_pleats": r"\bbox[- ]pleat",
    "a_line": r"\b(a[- ]line|skater|flared skirt)\b",
    "pencil": r"\b(pencil|straight skirt|fitted skirt)\b",
    "wide": r"\b(wide[- ]leg|wide|palazzo|baggy)\b",
    "slim": r"\b(slim|skinny|tapered)\b",
    "flared": r"\b(flare|flared|bootcut|bell[- ]bottom)s?\b",
    "jeans": r"\b(jeans|five[- ]pocket)\b",
    "cargo": r"\bcargos?\b",
    "pockets": r"\bpockets?\b",
}


def _said(prompt: str, word: str) -> bool:
    return re.search(_WORDS[word], prompt.lower()) is not None


@dataclass(frozen=True)
class GarmentDesign:
    """A garment's construction. Every field is honoured by the pattern; what is not goes in ``notes``."""

    kind: str
    """One of KINDS."""
    category: str
    """The spec's category (decides the openings' names and the later stages' expectations)."""
    fit: str
    length: str
    sleeve: str
    """``none`` (armholes), ``cap``, ``short``, ``elbow``, ``three_quarter``, ``long``."""
    neckline: str = "crew"
    open_front: bool = False
    skirt: str = "a_line"
    """``straight`` (pencil), ``a_line`` or ``pleated``."""
    pleats: int = 0
    """Pleats per skirt panel (front and back each)."""
    pleat_kind: str = "knife"
    legs: str = "straight"
    ease_m: float = 0.1
    """Chest (tops) or hip (bottoms) ease: garment girth minus body girth."""
    flare: float = 0.0
    """Hem girth over hip girth minus one (skirts), or hem over thigh (trousers)."""
    pockets: str = "none"
    """Pockets sewn on as their own panels (trousers and shorts): ``none``, ``patch`` (two patch back pockets),
    ``jeans`` (pointed patch back pockets) or ``cargo`` (back pockets and a flapped cargo pocket on each thigh)."""
    notes: tuple[str, ...] = field(default_factory=tuple)

    def to_dict(self) -> dict:
        out = asdict(self)
        out["notes"] = list(self.notes)
        return out


def has_pattern(spec: GarmentSpec) -> bool:
    """Whether the pattern library sews this spec's category."""
    return spec.category != "jumpsuit"


def design_from_spec(spec: GarmentSpec, seed: int) -> GarmentDesign:
    """The design a prompt asks for; ``seed`` varies ease, pleat count and flare within the words' meaning."""
    rng = SeedVariation(seed, "design|" + spec.category)
    prompt, notes = spec.prompt, []
    fit_ease = {"tight": (0.03, 0.06), "regular": (0.08, 0.13), "loose": (0.16, 0.24)}[spec.fit]
    ease = rng.uniform("ease", *fit_ease)
    neckline = next((n for n in ("v", "scoop", "square", "boat") if _said(prompt, n)), "crew")
    common = dict(category=spec.category, fit=spec.fit, length=spec.length, neckline=neckline)
    if spec.category in ("skirt", "dress"):
        pleated = "pleats" in spec.details or _said(prompt, "box_pleats")
        shape = "pleated" if pleated else "straight" if _said(prompt, "pencil") else "a_line" if (
            _said(prompt, "a_line") or spec.fit != "tight") else "straight"
        flare = {"straight": rng.uniform("flare", -0.04, 0.02), "a_line": rng.uniform("flare", 0.25, 0.6),
                 "pleated": rng.uniform("flare", 0.0, 0.1)}[shape]
        pleats = int(round(rng.uniform("pleats", 4.0, 8.0))) if pleated else 0
        if spec.category == "skirt":
            kind = {"pleated": "pleated skirt", "a_line": "a-line skirt", "straight": "pencil skirt"}[shape]
            return GarmentDesign(kind=kind, sleeve="none", skirt=shape, pleats=pleats,
                                 pleat_kind="box" if _said(prompt, "box_pleats") else "knife",
                                 ease_m=min(ease, 0.08), flare=flare, notes=tuple(notes), **common)
        if pleated:
            notes.append("pleats: a dress's skirt is sewn without pleats for now (its bodice seam is one edge)")
            shape, pleats, flare = "a_line", 0, rng.uniform("flare", 0.25, 0.6)
        sleeve = spec.sleeve_length
        kind = "sleeveless dress" if sleeve == "none" else "dress"
        return GarmentDesign(kind=kind, sleeve=sleeve, skirt=shape, ease_m=ease, flare=flare, notes=tuple(notes),
                             **common)
    if spec.category in ("trousers", "shorts"):
        legs = next((w for w in ("wide", "slim", "flared") if _said(prompt, w)), None)
        legs = legs or {"tight": "slim", "regular": "straight", "loose": "wide"}[spec.fit]
        flare = {"slim": rng.uniform("flare", -0.35, -0.25), "straight": rng.uniform("flare", -0.15, -0.05),
                 "wide": rng.uniform("flare", 0.15, 0.35), "flared": rng.uniform("flare", 0.3, 0.5)}[legs]
        kind = "shorts" if spec.category == "shorts" else {"wide": "wide-leg trousers", "slim": "slim trousers",
                                                            "flared": "flared trousers"}.get(legs, "trousers")
        pockets = "cargo" if _said(prompt, "cargo") else "jeans" if _said(prompt, "jeans") else (
            "patch" if "pockets" in spec.details or _said(prompt, "pockets") else "none")
        if pockets == "cargo" and spec.category == "shorts":
            notes.append("cargo: shorts get patch back pockets; the leg is too short for a flapped cargo pocket")
            pockets = "patch"
        elif spec.category != "shorts" and pockets in ("cargo", "jeans"):
            kind = {"cargo": "cargo trousers", "jeans": "jeans"}[pockets]
        return GarmentDesign(kind=kind, sleeve="none", legs=legs, ease_m=min(ease, 0.1), flare=flare,
                             pockets=pockets, notes=tuple(notes), **common)
    # tops
    kind = spec.category
    open_front = _said(prompt, "open_front")
    for word in ("cardigan", "jacket", "coat"):
        if _said(prompt, word):
            kind, open_front = word, True
            ease += {"cardigan": 0.02, "jacket": 0.06, "coat": 0.1}[word]
            break
    else:
        if spec.category in ("long-sleeve shirt", "hoodie") and _said(prompt, "sweatshirt"):
            kind = "sweatshirt"
    if spec.category == "hoodie" or "hood" in spec.details:
        notes.append("hood: the pattern library has no hood panel yet; the garment is sewn without one")
    sleeve = "none" if spec.category == "tank top" else spec.sleeve_length
    if kind in ("cardigan", "jacket", "coat", "sweatshirt", "hoodie") and sleeve in ("none", "cap", "short"):
        sleeve = "long"
    return GarmentDesign(kind=kind, sleeve=sleeve, open_front=open_front, ease_m=ease, notes=tuple(notes), **common)
