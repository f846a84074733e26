"""The design: what the prompt asks of the garment's construction (kind, components and their parameters), read
from the spec and the prompt's words, with the seed's variation. The cut (metres on a body) comes from it in
``pipeline.pattern.cut``. The parse stage fills it and spec.json keeps it as ``design``
(``pipeline.pattern.design_record``); the template stage cuts what spec.json says.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, fields, replace
from typing import Any

from pipeline.errors import InvalidInput
from pipeline.parse.spec import CATEGORIES, FITS, GARMENT_LENGTHS, SLEEVE_LENGTHS, GarmentSpec
from pipeline.pattern.variation import SeedVariation

KINDS: tuple[str, ...] = (
    "t-shirt", "long-sleeve shirt", "tank top", "sweatshirt", "hoodie", "cardigan", "jacket", "coat",
    "dress", "sleeveless dress", "pleated skirt", "a-line skirt", "pencil skirt",
    "trousers", "wide-leg trousers", "slim trousers", "flared trousers", "shorts",
    "jeans", "cargo trousers", "circle skirt", "half-circle skirt", "gathered skirt", "tiered skirt",
    "wrap skirt", "jumpsuit", "overalls",
    "shirt", "polo", "blouse", "vest",
)
"""Garment kinds the pattern library sews: every category the parser gives has a pattern, and sewing one is the
only way a template is made."""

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
    "circle skirt": "a red circle mini skirt",
    "half-circle skirt": "a navy half-circle skirt",
    "gathered skirt": "a floral gathered skirt",
    "tiered skirt": "a white tiered maxi skirt",
    "wrap skirt": "a navy wrap skirt",
    "jumpsuit": "a black jumpsuit",
    "overalls": "denim overalls",
    "shirt": "a white button-down oxford shirt",
    "polo": "a navy polo shirt",
    "blouse": "a white silk blouse with puff sleeves",
    "vest": "a black buttoned vest",
}
"""One prompt per kind that the parser and the design read as that kind (tests and bench.template_sewn)."""

NECKLINES = ("crew", "v", "scoop", "square", "boat", "off_shoulder")
OFF_SHOULDER_KINDS = ("t-shirt", "long-sleeve shirt", "sweatshirt", "blouse", "tank top", "dress", "sleeveless dress")
"""Kinds cut off-shoulder when the words say so (a tank top and a sleeveless dress get short sleeves, said in
notes); shirts, polos, vests, cardigans, jackets, coats and hoodies keep their own neckline (a collar, placket,
open front or hood needs a neck to sew to), and so do jumpsuits (the elastic would carry the legs' weight)."""
SKIRT_SHAPES = ("straight", "a_line", "pleated", "circle", "half_circle", "gathered", "tiered", "wrap")
LEG_SHAPES = ("slim", "straight", "wide", "flared")
STRAPS = ("none", "bib", "spaghetti", "halter")
PLEAT_KINDS = ("knife", "box")
POCKETS = ("none", "patch", "jeans", "cargo", "chest", "pouch")
CLOSURES = ("none", "buttons", "half_placket", "zip", "double_breasted")
COLLAR_STYLES = ("none", "shirt", "polo", "mandarin", "peter_pan", "turtleneck")
"""``none`` and the styles of pipeline.pattern.library.collars.COLLARS (a test keeps the two equal)."""
LAPEL_STYLES = ("none", "notched", "peak")
"""``none`` and the styles of pipeline.pattern.library.lapels.LAPEL_STYLES (a test keeps the two equal)."""
LAPEL_KINDS = ("jacket", "coat", "cardigan", "vest")
"""Kinds cut with lapels when the words ask (jackets and coats have them unless the words say otherwise)."""
SLEEVE_STYLES = ("set_in", "puff", "bell", "raglan")
DOUBLE_BREASTED_KINDS = ("jacket", "coat", "vest")
"""Kinds sewn double-breasted when the words say so (others say in notes that they are not)."""
CHEST_POCKET_KINDS = ("shirt", "t-shirt", "long-sleeve shirt", "polo")
"""Kinds that take a chest pocket when the words ask for pockets (others say in notes that they are sewn without)."""
BELT_KINDS = ("coat", "jacket", "cardigan", "dress", "sleeveless dress")
"""Kinds that take a belt when the words ask for one (belt, belted, sash): worn over the garment at the natural waist,
they cinch it there. Not cropped (the belt needs the garment to reach below the waist); others say in notes that
they are sewn without (pipeline.pattern.unbuilt)."""
POUCH_KINDS = ("hoodie", "sweatshirt")
"""Kinds that take a pouch (kangaroo) pocket: when the words ask for a kangaroo, pouch or muff pocket or for
pockets, and a hooded one unless the words refuse pockets (most hoodies have one)."""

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
    "a_line": r"\b(a[- ]line|flared skirt)\b",
    "pencil": r"\b(pencil|straight skirt|fitted skirt)\b",
    "wide": r"\b(wide[- ]leg|wide|palazzo|baggy)\b",
    "slim": r"\b(slim|skinny|tapered)\b",
    "flared": r"\b(flare|flared|bootcut|bell[- ]bottom)s?\b",
    "jeans": r"\b(jeans|five[- ]pocket)\b",
    "cargo": r"\bcargos?\b",
    "kangaroo": r"\b(kangaroo|pouch|muff)[- ]pockets?\b",
    "circle": r"\b((full[- ])?circle|skater)\b",  # a skater skirt or dress: a short circle skirt
    "half_circle": r"\b(half|semi)[- ]circle\b",
    "gathered": r"\b(gathered|gathers|dirndl|peasant skirt)\b",
    "tiered": r"\b(tiered|tiers?|ruffle[ds]? tiers)\b",
    "wrap": r"\b(wrap|wrap[- ]around|wrapped)[- ]skirts?\b",
    "wrap_dress": r"\b(wrap|wrap[- ]around|wrapped|wrap[- ]over)[- ]dress(es)?\b",
    "overalls": r"\b(overalls|dungarees|bib)\b",
    "spaghetti": r"\b(spaghetti|thin|skinny|narrow)[- ]straps?\b|\b(camisoles?|camis?|slip[- ]dress(es)?)\b",
    "strapless": r"\b(strapless|tube[- ]tops?|bandeau)\b",
    "halter": r"\bhalter(s|[- ]?necks?|[- ]?necked)?\b",
    "off_shoulder": r"\boff[- ](the[- ])?shoulders?\b|\bbardot\b",
    # a belt tied rather than buckled (the belt is sewn closed with a buckle: pipeline.pattern.library.belt)
    "tied_belt": r"\bsash(es)?\b|\b(tie|tied)[- ]?belt(ed|s)?\b",
    # sleeves the words ask for (not "sleeveless")
    "sleeves": r"\b(sleeves?|sleeved)\b",
    # tops' kinds and components (pipeline.pattern.library.dressed)
    "shirt": r"\b(button[- ]?(down|up)s?|oxfords?|flannels?|dress shirts?)\b|(?<![\w-])(?<!\bt )(?<!sleeve )(?<!sleeved )shirts?\b",
    "polo": r"\bpolos?\b",
    "blouse": r"\bblouses?\b",
    "vest": r"\b(vest|waistcoat|gilet)s?\b(?![- ]top)",
    "hood": r"\bhood(s|ed|ie|ies|y)?\b",
    "zip": r"\b(zip|zips|zipped|zipper|zip[- ]up|zip[- ]front)\b",
    "buttons": r"\bbutton(s|ed)?\b",
    "double_breasted": r"\bdouble[- ]?breasted\b",
    "collar": r"\bcollar(s|ed)?\b",
    "mandarin": r"\b(mandarin|band|nehru|grandad|stand[- ]up|stand[- ]collar)",
    "turtleneck": r"\b(turtle|roll|mock|funnel)[- ]?necks?\b",
    "peter_pan": r"\bpeter[- ]pan\b",
    "puff": r"\bpuff(ed|y)?\b",
    "bell": r"\bbell[- ]sleeve",
    "raglan": r"\braglan\b",
    "cuffs": r"\bcuff(s|ed)?\b",
    "lapels": r"\blapels?\b|\bshawl[- ]?collar",
    "peak": r"\bpeak(ed)?[- ]lapels?\b",
    "shawl": r"\bshawl[- ]?(collar|lapel)",
    # a collarless jacket, or one whose words refuse its collar or lapels (the parser's refusals drop details, not
    # a kind's own make)
    "collarless": r"\bcollarless\b|\blapel-?less\b|\b(no|without)\s+(a\s+|any\s+)?(collar|lapel)s?\b",
    # jackets whose make has no lapels: a bomber's rib band, a parka's or anorak's hooded funnel (and a trucker's
    # shirt collar, below)
    "unlapelled": r"\b(bomber|parka|anorak|puffer|windbreaker)s?\b",
    # a denim (trucker) jacket: a pointed shirt collar on a buttoned front
    "trucker": r"\b(denim|jean|trucker|western)[- ]jackets?\b",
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
    """``crew``, ``v``, ``scoop``, ``square``, ``boat`` (the bodice's neck curve), or ``off_shoulder``: one loop
    across the chest above the bust, round the upper arms below the shoulder points and across the back, sleeves
    in raglan seams under a stiffened casing cut shorter than the path round the chest and arms
    (pipeline.pattern.library.offshoulder; on OFF_SHOULDER_KINDS, pullovers without collar or hood)."""
    open_front: bool = False
    skirt: str = "a_line"
    """``straight`` (pencil), ``a_line``, ``pleated``, ``circle`` / ``half_circle`` (gores whose hems add up
    to a full / half circle's), ``gathered`` (rectangles ``gather`` x the waistband, the extra tucked at the band
    every few cm), ``tiered``
    (``tiers`` tiers, each ``gather`` x the one above) or ``wrap`` (two A-line fronts crossing over the centre
    front, the overlap's edge an opening, in a closed band: pipeline.pattern.library.wrap)."""
    gather: float = 1.0
    """Gathered and tiered skirts: a gathered edge's length over the seam it is gathered onto."""
    tiers: int = 1
    straps: str = "none"
    """Jumpsuits: ``none`` (sleeves as the spec says; without them, 9 cm straps) or ``bib`` (overalls: 11 cm
    straps over a square bib cut 5 cm deeper at the front). Tank tops and sleeveless dresses: ``spaghetti``
    (1.5-2.2 cm straps sewn on over a bodice cut straight across the bust; "strapless" is sewn so, with a
    note) or ``halter`` (a front cut up to the base of the neck, a back cut low and straight across, and a
    2.8-3.6 cm strap from the front's top ends round the back of the neck, sewn closed at the centre back:
    pipeline.pattern.library.halter; a halter dress is sleeveless). A halter is a strap construction, not only a
    neckline's shape: what carries the bodice (its shoulders, spaghetti straps, the neck) is what this field says,
    and like spaghetti straps it takes no sleeves, collar, hood or front closure."""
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
    ``jeans`` (pointed patch back pockets, scoop front pockets over a facing panel, and a back yoke) or ``cargo``
    (back pockets and a flapped cargo pocket on the side of each thigh); on shirts, t-shirts, long-sleeve shirts and
    polos ``chest`` (one 11 x 13 cm patch pocket on the left chest, its mouth 3 cm above the armhole's foot); on
    hoodies (by default) and sweatshirts ``pouch`` (a kangaroo pocket: a trapezoid across the belly from 4 to 22 cm
    above the hem, its bottom 60% of the front's width, sewn along its top and bottom with its back, its slanted
    sides the hand openings ``pocket_pouch_l`` and ``pocket_pouch_r``; on a zipped front split in two halves, each
    sewn along its top, its side 3 cm off the zip and its bottom)."""
    closure: str = "none"
    """Tops: ``none`` (a pullover, or an open front when ``open_front``), ``buttons`` (a button placket the
    fronts' overlap wide, hem to neck: shirt, vest, buttoned jacket), ``half_placket`` (a polo's, the neck's
    first 14 cm), ``zip`` (the fronts sewn at the centre, the seam standing out as teeth) or ``double_breasted``
    (jackets, coats, vests: a 10 cm overlap as the placket, hem to neck, two rows of buttons from the chest
    down)."""
    buttons: int = 0
    """Buttons on the placket (real discs in the mesh, 3 mm proud)."""
    collar: str = "none"
    """Tops: ``none``, ``shirt`` (one-piece with points), ``polo``, ``mandarin`` (a stand), ``peter_pan`` (flat,
    rounded, over the shoulders), ``turtleneck`` (a 7 cm tube sewn closed at the centre back, pullovers); a panel
    sewn to the neckline."""
    hood: bool = False
    """Tops: a two-panel hood sewn to the neckline (the ``neck`` opening becomes ``hood``)."""
    sleeve_style: str = "set_in"
    """``set_in``, ``puff`` (cap 1.35x the armhole, gathered in), ``bell`` (hem 1.9x the underarm width) or
    ``raglan`` (the cap runs up to the neckline in diagonal seams; pullovers without a hood)."""
    cuffs: bool = False
    """Long sleeves end in a cuff band sewn on."""
    lapels: str = "none"
    """Tops with an open, buttoned or double-breasted front: ``none``, ``notched`` or ``peak``: the fronts turned
    back over the chest above the break point (just above the top button) as lapel panels, and a fall collar
    turned down over the shoulders from gorge point to gorge point, the two meeting at the notch
    (pipeline.pattern.library.lapels); ``collar`` is then ``none``. Jackets and coats have notched lapels unless
    the words ask for another neckline (zip, mandarin or stand collar, hood, collarless, a bomber or parka);
    cardigans and vests when the words say lapels."""
    belt: bool = False
    """Coats, jackets, cardigans and dresses (BELT_KINDS, not cropped): a 3.5-4.5 cm interfaced belt round the
    natural waist (on a dress just above its waist seam), in a front and a back half each sewn at its ends to belt
    carriers 3.5 cm either side of the side seams, closed at the centre front with a round buckle; cut 12% shorter
    than the garment's girth there (no tighter than the body's plus 8 cm), so it cinches the garment in. Its halves
    are the openings ``belt_front`` and ``belt_back`` (pipeline.pattern.library.belt)."""
    notes: tuple[str, ...] = field(default_factory=tuple)

    def to_dict(self) -> dict:
        out = asdict(self)
        out["notes"] = list(self.notes)
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], where: str = "design") -> "GarmentDesign":
        """The design ``to_dict`` wrote, every field checked: a missing, unknown, ill-typed or out-of-vocabulary
        field raises InvalidInput naming it as ``<where>.<field>`` (a design is only ever written whole, so a
        missing field is a damaged file, not an older one)."""
        if not isinstance(data, Mapping):
            raise InvalidInput(f"{where}: expected a JSON object, got {type(data).__name__}", field=where)
        names = [f.name for f in fields(cls)]
        unknown = sorted(set(data) - set(names))
        if unknown:
            raise InvalidInput(f"{where}: unknown field(s) {', '.join(map(str, unknown))}", field=where)
        values = {}
        for f in fields(cls):
            name = f"{where}.{f.name}"
            if f.name not in data:
                raise InvalidInput(f"{name}: missing", field=name)
            values[f.name] = _checked_value(name, str(f.type), data[f.name], _VOCABULARIES.get(f.name))
        return cls(**values)


_VOCABULARIES: dict[str, tuple[str, ...]] = {
    "kind": KINDS, "category": CATEGORIES, "fit": FITS, "length": GARMENT_LENGTHS, "sleeve": SLEEVE_LENGTHS,
    "neckline": NECKLINES, "skirt": SKIRT_SHAPES, "straps": STRAPS, "pleat_kind": PLEAT_KINDS, "legs": LEG_SHAPES,
    "pockets": POCKETS, "closure": CLOSURES, "collar": COLLAR_STYLES, "sleeve_style": SLEEVE_STYLES,
    "lapels": LAPEL_STYLES,
}
"""The closed vocabularies of GarmentDesign's text fields (the pattern library branches on these values)."""


def _checked_value(name: str, annotation: str, value: Any, vocabulary: tuple[str, ...] | None) -> Any:
    """``value`` as the field annotated ``annotation`` holds it, or InvalidInput naming ``name``."""
    def refuse(expected: str) -> InvalidInput:
        return InvalidInput(f"{name}: expected {expected}, got {value!r}", field=name)

    if annotation == "str":
        if not isinstance(value, str):
            raise refuse("text")
        if vocabulary is not None and value not in vocabulary:
            raise refuse(f"one of {', '.join(vocabulary)}")
        return value
    if annotation == "bool":
        if not isinstance(value, bool):
            raise refuse("true or false")
        return value
    # JSON has no bool/int distinction that Python keeps apart from numbers: true is refused as a number
    if annotation == "int":
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise refuse("a whole number >= 0")
        return value
    if annotation == "float":
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise refuse("a finite number")
        return float(value)
    if annotation == "tuple[str, ...]":
        if not isinstance(value, (list, tuple)) or not all(isinstance(v, str) for v in value):
            raise refuse("a list of text")
        return tuple(value)
    raise TypeError(f"{name}: no check for a field annotated {annotation}")  # a new field needs its check here


def has_pattern(spec: GarmentSpec) -> bool:
    """Whether the pattern library sews this spec's category (every category the parser gives, since
    jumpsuits are sewn)."""
    return True


def design_from_spec(spec: GarmentSpec, seed: int) -> GarmentDesign:
    """The design a prompt asks for; ``seed`` varies ease, pleat count and flare within the words' meaning. Every
    feature the prompt names that the design does not sew is said in its notes (``pipeline.pattern.unbuilt``)."""
    from pipeline.pattern.unbuilt import unbuilt_notes

    design = _design(spec, seed)
    extra = unbuilt_notes(spec, design)
    return replace(design, notes=design.notes + extra) if extra else design


def _design(spec: GarmentSpec, seed: int) -> GarmentDesign:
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
        if _said(prompt, "wrap") and spec.category == "skirt":
            return _wrap_skirt(prompt, rng, ease, common)
        full = next((w for w in FULL_SKIRTS if _said(prompt, w)), None)
        if not full and (_said(prompt, "wrap") or _said(prompt, "wrap_dress")):
            # the wrap skirt's crossing fronts under a closed bodice: what a wrap dress's skirt is
            notes.append("wrap: the dress's skirt is a wrap skirt, its bodice sewn closed (crossing wrap bodice "
                         "fronts are not built)")
            if pleated:
                notes.append("pleats: a wrap skirt is sewn without pleats")
            pleated, shape = False, "wrap"
        if full and spec.category == "skirt":
            return _full_skirt(full, prompt, rng, ease, common)
        if full and pleated:
            notes.append(f"pleats: a {full.replace('_', '-')} skirt is sewn without pleats")
            pleated = False
        shape = full or shape
        gather, tiers = _fullness(full, prompt, rng) if full else (1.0, 1)
        flare = {"straight": rng.uniform("flare", -0.04, 0.02), "a_line": rng.uniform("flare", 0.25, 0.6),
                 "pleated": rng.uniform("flare", 0.0, 0.1), "wrap": rng.uniform("flare", 0.15, 0.35)}.get(shape, 0.0)
        pleats = int(round(rng.uniform("pleats", 4.0, 8.0))) if pleated else 0
        if spec.category == "skirt":
            kind = {"pleated": "pleated skirt", "a_line": "a-line skirt", "straight": "pencil skirt"}[shape]
            return GarmentDesign(kind=kind, sleeve="none", skirt=shape, pleats=pleats,
                                 pleat_kind="box" if _said(prompt, "box_pleats") else "knife",
                                 ease_m=min(ease, 0.08), flare=flare, notes=tuple(notes), **common)
        kind = "sleeveless dress" if spec.sleeve_length == "none" else "dress"
        # an off-shoulder dress has sleeves hanging from its neckline; it takes no straps
        off_shoulder = _off_shoulder(spec, prompt, kind, spec.sleeve_length, False, rng, notes)
        straps = "none" if off_shoulder else _straps(prompt, notes)
        if off_shoulder:
            sleeve, parts = off_shoulder
        else:
            sleeve = "none" if straps != "none" else spec.sleeve_length
            if straps == "halter" and _said(prompt, "sleeves") and spec.sleeve_length != "none":
                notes.append(f"halter: the dress is sewn sleeveless, without the "
                             f"{spec.sleeve_length.replace('_', '-')} sleeves asked for (a halter's armholes run up "
                             "to the neck: there is no shoulder to set a sleeve into)")
            # the bodice takes the tops' components (a shirt dress's collar and placket, a hood, styled sleeves)
            parts = _top_parts(spec, prompt, "dress", sleeve, False, rng, notes)
        kind = "sleeveless dress" if sleeve == "none" else "dress"
        if parts.pop("neckline_v", False) and neckline == "crew":
            common["neckline"] = "v"
        if off_shoulder:
            _off_shoulder_neckline(prompt, common, notes)
        _no_components_on_straps(straps, parts, notes)
        # a pleated or full dress's skirt hangs from a waistband sewn to the bodice (the band takes the tucks, the
        # gores' tops, a gathered tier's top)
        return GarmentDesign(kind=kind, sleeve=sleeve, skirt=shape, pleats=pleats, gather=round(gather, 3),
                             tiers=tiers, pleat_kind="box" if _said(prompt, "box_pleats") else "knife", ease_m=ease,
                             flare=flare,
                             straps=straps, belt=_belt(spec, prompt, kind, notes), notes=tuple(notes), **common,
                             **parts)
    if spec.category in ("trousers", "shorts"):
        legs = next((w for w in ("wide", "slim", "flared") if _said(prompt, w)), None)
        legs = legs or {"tight": "slim", "regular": "straight", "loose": "wide"}[spec.fit]
        flare = {"slim": rng.uniform("flare", -0.35, -0.25), "straight": rng.uniform("flare", -0.15, -0.05),
                 "wide": rng.uniform("flare", 0.15, 0.35), "flared": rng.uniform("flare", 0.3, 0.5)}[legs]
        kind = "shorts" if spec.category == "shorts" else {"wide": "wide-leg trousers", "slim": "slim trousers",
                                                            "flared": "flared trousers"}.get(legs, "trousers")
        pockets = "cargo" if _said(prompt, "cargo") else "jeans" if _said(prompt, "jeans") else (
            "patch" if "pockets" in spec.details else "none")
        if pockets == "cargo" and spec.category == "shorts":
            notes.append("cargo: shorts get patch back pockets; the leg is too short for a flapped cargo pocket")
            pockets = "patch"
        elif spec.category != "shorts" and pockets in ("cargo", "jeans"):
            kind = {"cargo": "cargo trousers", "jeans": "jeans"}[pockets]
        return GarmentDesign(kind=kind, sleeve="none", legs=legs, ease_m=min(ease, 0.1), flare=flare,
                             pockets=pockets, notes=tuple(notes), **common)
    if spec.category == "jumpsuit":
        return _jumpsuit(spec, prompt, rng, ease, common)
    # tops
    kind = spec.category
    open_front = _said(prompt, "open_front")
    for word in ("cardigan", "jacket", "coat"):
        if _said(prompt, word):
            kind, open_front = word, True
            ease += {"cardigan": 0.02, "jacket": 0.06, "coat": 0.1}[word]
            break
    else:
        kind = _top_kind(spec, prompt) or kind
        if kind == spec.category and spec.category in ("long-sleeve shirt", "hoodie") and _said(prompt, "sweatshirt"):
            kind = "sweatshirt"
    sleeve = "none" if spec.category == "tank top" or kind == "vest" else spec.sleeve_length
    if kind in ("cardigan", "jacket", "coat", "sweatshirt", "hoodie") and sleeve in ("none", "cap", "short"):
        sleeve = "long"
    if kind == "polo" and sleeve == "none":
        sleeve = "short"
    off_shoulder = _off_shoulder(spec, prompt, kind, sleeve, open_front, rng, notes)
    if off_shoulder:
        sleeve, parts = off_shoulder
    else:
        parts = _top_parts(spec, prompt, kind, sleeve, open_front, rng, notes)
    if off_shoulder and kind == "tank top":
        kind = "t-shirt"  # sleeved now: a short-sleeved top
    if parts.pop("neckline_v", False) and neckline == "crew":
        common["neckline"] = "v"
    straps = "none"
    if off_shoulder:
        _off_shoulder_neckline(prompt, common, notes)
    elif _said(prompt, "halter") and not (sleeve == "none" and kind == "tank top" and not open_front):
        notes.append(f"halter: a {kind} keeps its own shoulders (a halter is cut on tank tops, "
                     "sleeveless dresses and dresses)")
    elif _said(prompt, "spaghetti") or _said(prompt, "strapless") or _said(prompt, "halter"):
        if sleeve == "none" and kind == "tank top" and not open_front:
            straps = _straps(prompt, notes)
            _no_components_on_straps(straps, parts, notes)
        else:
            notes.append(f"straps: a {kind.replace('-', ' ')} keeps its own shoulders (spaghetti straps and strapless "
                         "are cut on tank tops and sleeveless dresses)")
    if parts["closure"] != "none":
        open_front = False
    # a pouch pocket is no patch on the chest: where a pouch is not sewn it stays a note (pipeline.pattern.unbuilt)
    wants_pocket = "pockets" in spec.details and not _said(prompt, "kangaroo")
    pockets = "chest" if kind in CHEST_POCKET_KINDS and straps == "none" and wants_pocket else "none"
    if _pouch(spec, prompt, kind, parts["closure"], open_front, parts["hood"]):
        pockets = "pouch"
    return GarmentDesign(kind=kind, sleeve=sleeve, open_front=open_front, ease_m=ease, straps=straps,
                         pockets=pockets, belt=_belt(spec, prompt, kind, notes), notes=tuple(notes), **common, **parts)


def _belt(spec: GarmentSpec, prompt: str, kind: str, notes: list[str]) -> bool:
    """Whether the garment is belted: the words ask for a belt (the parser's detail, which "without a belt" drops)
    and the kind takes one (BELT_KINDS, not cropped); a sash or tie belt is sewn buckled, said in ``notes``. Where
    it is not sewn, pipeline.pattern.unbuilt says so."""
    belted = "belt" in spec.details and kind in BELT_KINDS and spec.length != "cropped"
    if belted and _said(prompt, "tied_belt"):
        notes.append("sash: sewn as a belt closed at the front with a round buckle (a tied knot and its hanging ends "
                     "are not built)")
    return belted


def _off_shoulder(spec: GarmentSpec, prompt: str, kind: str, sleeve: str, open_front: bool, rng: SeedVariation,
                  notes: list[str]) -> tuple[str, dict] | None:
    """(sleeve length, parts as ``_top_parts`` gives them) of a top cut off-shoulder, or None where the words do
    not ask it or the top cannot take it (the caller then cuts the top as usual). Cut on
    OFF_SHOULDER_KINDS as pullovers without a hood or front closure (those need a neck edge to be sewn to), a
    collar dropped; a sleeveless one gets short sleeves; each of those said in ``notes``. Negated words ("not
    off-shoulder") ask nothing."""
    from pipeline.pattern.unbuilt import plain_match

    if not plain_match(prompt.lower(), _WORDS["off_shoulder"]):
        return None
    what = kind.replace("-", " ")
    if kind not in OFF_SHOULDER_KINDS or open_front:
        notes.append(f"off-shoulder: a{'n' if what[0] in 'aeiou' else ''} {what} keeps its own neckline and "
                     "shoulders (an off-shoulder neckline is cut on t-shirts, tops, blouses, sweaters, "
                     "sweatshirts and dresses: pullovers without a collar, placket or hood)")
        return None
    sleeved = "short" if sleeve == "none" else sleeve
    # the components the words ask, looked at first without their notes (the same seed gives the same ones)
    trial = _top_parts(spec, prompt, kind, sleeved, open_front, rng, [])
    if trial["closure"] != "none" or trial["hood"]:
        taken = "a hood" if trial["hood"] else "a zip" if trial["closure"] == "zip" else "a button placket"
        notes.append(f"off-shoulder: the {what} keeps its own neckline and shoulders ({taken} needs a neck edge "
                     "to be sewn to)")
        return None
    if sleeve == "none":
        notes.append(f"off-shoulder: the {what} is sewn with short sleeves (an off-shoulder neckline runs round "
                     "the upper arms: the sleeves hang from it)")
    parts = _top_parts(spec, prompt, kind, sleeved, open_front, rng, notes)
    if parts["collar"] != "none":
        notes.append(f"collar: an off-shoulder neckline is sewn without the {parts['collar'].replace('_', ' ')} "
                     "collar (it has no neck edge to sew one to)")
        parts["collar"] = "none"
    return sleeved, parts


def _off_shoulder_neckline(prompt: str, common: dict, notes: list[str]) -> None:
    """The design's neckline made ``off_shoulder``; another neckline or a strap the words ask is said in
    ``notes`` (the off-shoulder loop replaces them)."""
    if common["neckline"] != "crew":
        notes.append(f"{common['neckline']}: the neckline is cut off-shoulder")
    common["neckline"] = "off_shoulder"
    for word, what in (("halter", "halter"), ("spaghetti", "spaghetti straps"), ("strapless", "strapless")):
        if _said(prompt, word):
            notes.append(f"{what}: sewn off-shoulder (the sleeves' neckline round the upper arms holds it up)")


def _pouch(spec: GarmentSpec, prompt: str, kind: str, closure: str, open_front: bool, hood: bool) -> bool:
    """Whether a top gets a pouch pocket: a pullover or zipped hoodie or sweatshirt (a zip splits the pouch in two,
    as on real zip hoodies), not cropped (the pouch needs 26 cm of front above the hem), whose words ask for a
    kangaroo, pouch or muff pocket or for pockets, or a hooded one whose words do not refuse pockets (most hoodies
    have one). Where the words ask and it is not sewn, a note says so (pipeline.pattern.unbuilt)."""
    from pipeline.pattern.unbuilt import negated_match, plain_match

    if kind not in POUCH_KINDS or closure not in ("none", "zip") or open_front or spec.length == "cropped":
        return False
    words = prompt.lower()
    refused = negated_match(words, _WORDS["kangaroo"]) or negated_match(words, r"\b(pockets?|pouch(es)?)\b")
    asked = plain_match(words, _WORDS["kangaroo"]) or "pockets" in spec.details
    return asked or (hood and not refused)


FULL_SKIRTS = ("half_circle", "circle", "tiered", "gathered")
"""Skirt shapes cut from their own panels (pipeline.pattern.library.skirts_full) and hung from a waistband, on
skirts and dresses; the first the prompt says wins (a half circle before a circle)."""
FULL_SKIRT_WORDS = "|".join(_WORDS[shape] for shape in FULL_SKIRTS)
"""The words that ask for any of them (pipeline.pattern.unbuilt notes them on other kinds)."""


def _fullness(shape: str, prompt: str, rng: SeedVariation) -> tuple[float, int]:
    """A full skirt's gathering (its top over the seam it is gathered onto) and tier count, from the seed."""
    gather = rng.uniform("gather", 1.4, 1.6) if shape == "gathered" else rng.uniform("gather", 1.3, 1.5) \
        if shape == "tiered" else 1.0
    tiers = (3 if re.search(r"\b(three|3)[- ]tier", prompt.lower()) else 2) if shape == "tiered" else 1
    return gather, tiers


def _full_skirt(shape: str, prompt: str, rng: SeedVariation, ease: float, common: dict) -> GarmentDesign:
    """Circle, half-circle, gathered and tiered skirts (their fullness from the words, the amount from the seed)."""
    notes = []
    if _said(prompt, "box_pleats") or re.search(r"\bpleat", prompt.lower()):
        notes.append(f"pleats: a {shape.replace('_', '-')} skirt is sewn without pleats")
    kind = {"circle": "circle skirt", "half_circle": "half-circle skirt", "gathered": "gathered skirt",
            "tiered": "tiered skirt"}[shape]
    gather, tiers = _fullness(shape, prompt, rng)
    return GarmentDesign(kind=kind, sleeve="none", skirt=shape, gather=round(gather, 3), tiers=tiers,
                         ease_m=min(ease, 0.08), flare=0.0, notes=tuple(notes), **common)


def _wrap_skirt(prompt: str, rng: SeedVariation, ease: float, common: dict) -> GarmentDesign:
    """A wrap skirt: A-line fronts crossing over (the flare from the seed, a little less than an A-line's: the
    overlap's edge hangs straighter)."""
    notes = []
    if "pleat" in prompt.lower():
        notes.append("pleats: a wrap skirt is sewn without pleats")
    return GarmentDesign(kind="wrap skirt", sleeve="none", skirt="wrap", ease_m=min(ease, 0.08),
                         flare=rng.uniform("flare", 0.15, 0.35), notes=tuple(notes), **common)


def _jumpsuit(spec: GarmentSpec, prompt: str, rng: SeedVariation, ease: float, common: dict) -> GarmentDesign:
    """A bodice on trousers: sleeves as the spec says; without sleeves, tank straps, spaghetti straps or an
    overalls' bib (straps and a square front)."""
    notes = []
    overalls = _said(prompt, "overalls")
    sleeve = "none" if overalls else spec.sleeve_length
    straps = "bib" if overalls else "none"
    if _said(prompt, "spaghetti"):
        notes.append("spaghetti straps: a jumpsuit's straps carry its legs' weight; they are sewn 9 cm wide (3 cm "
                     "straps sheared and cut into the shoulders on the cloth engine)")
    if _said(prompt, "strapless"):
        notes.append("strapless: a jumpsuit is sewn with straps (a strapless bodice needs boning the cloth "
                     "engine cannot hold up)")
    legs = next((w for w in ("wide", "slim", "flared") if _said(prompt, w)), None)
    legs = legs or {"tight": "slim", "regular": "straight", "loose": "wide"}[spec.fit]
    flare = {"slim": rng.uniform("flare", -0.35, -0.25), "straight": rng.uniform("flare", -0.15, -0.05),
             "wide": rng.uniform("flare", 0.15, 0.35), "flared": rng.uniform("flare", 0.3, 0.5)}[legs]
    pockets = "patch" if (overalls or "pockets" in spec.details) else "none"
    if overalls:
        common = dict(common, neckline="square")
    return GarmentDesign(kind="overalls" if overalls else "jumpsuit", sleeve=sleeve, legs=legs, ease_m=ease,
                         flare=flare, pockets=pockets, straps=straps, notes=tuple(notes), **common)


def _straps(prompt: str, notes: list[str]) -> str:
    """``halter``, ``spaghetti`` or ``none``, from the words (a camisole or a slip dress has spaghetti straps;
    strapless is sewn with them, said in ``notes``; a halter wins over both, said in ``notes``)."""
    if _said(prompt, "halter"):
        for word, what in (("spaghetti", "spaghetti straps"), ("strapless", "strapless")):
            if _said(prompt, word):
                notes.append(f"{what}: sewn as a halter (the halter's strap round the neck carries the bodice)")
        return "halter"
    if _said(prompt, "strapless"):
        notes.append("strapless: sewn with spaghetti straps (the straps option): a strapless bodice slid down to the "
                     "hips on the cloth engine (tried on a top cut 12 cm under the chest girth; no boning holds it)")
        return "spaghetti"
    return "spaghetti" if _said(prompt, "spaghetti") else "none"


def _no_components_on_straps(straps: str, parts: dict, notes: list[str]) -> None:
    """A strap neckline has no shoulders to hang a collar, hood or placket from: those are dropped, said in
    ``notes``."""
    if straps == "none":
        return
    dropped = [name for name, off in (("collar", "none"), ("hood", False), ("closure", "none")) if parts[name] != off]
    for name in dropped:
        parts[name] = {"collar": "none", "hood": False, "closure": "none"}[name]
    if dropped:
        parts["buttons"] = 0
        notes.append(f"{', '.join(dropped)}: a {straps} bodice is sewn without it")


def _top_kind(spec: GarmentSpec, prompt: str) -> str | None:
    """A shirt, polo, blouse or vest when the words say one (checked after cardigan / jacket / coat)."""
    if spec.category not in ("t-shirt", "long-sleeve shirt", "tank top"):
        return None
    for kind in ("polo", "vest", "blouse", "shirt"):
        if _said(prompt, kind):
            return kind
    if "buttons" in spec.details and "collar" in spec.details:
        return "shirt"  # the lexicon's button-down / dress shirt words
    return None


def _raglan_or_note(style: str, sleeve: str, closure: str, hood: bool, collar: str, notes: list[str]) -> str:
    """``raglan`` where the top can take raglan sleeves (a sleeved pullover without a hood); otherwise the style
    asked for beside it, and a note saying why."""
    if sleeve == "none":
        return style  # the sleeveless note below says it
    if closure != "none" or hood:
        what = "a hood" if hood else "a front opening or placket"
        notes.append(f"raglan: set-in sleeves are sewn on a top with {what} (raglan sleeves are cut for pullovers)")
        return style
    if style != "set_in":
        notes.append(f"{style}: a raglan sleeve is sewn without the {style}")
    return "raglan"


def _top_parts(spec: GarmentSpec, prompt: str, kind: str, sleeve: str, open_front: bool, rng: SeedVariation,
               notes: list[str]) -> dict:
    """Closure, buttons, collar, hood, sleeve style and cuffs of a top (GarmentDesign's fields of those names)."""
    # the parser's details, not the bare word: it has already read "a hoodie with no hood"
    hood = "hood" in spec.details
    closure, buttons = "none", 0
    if kind in DOUBLE_BREASTED_KINDS and _said(prompt, "double_breasted"):
        # overlapping fronts, buttoned in two rows of 2-3
        closure, buttons = "double_breasted", 2 * int(round(rng.uniform("buttons", 2.0, 3.0)))
    elif kind == "shirt" or (kind == "vest" and not open_front):
        closure, buttons = "buttons", int(round(rng.uniform("buttons", 6.0, 8.0) if kind == "shirt" else
                                                rng.uniform("buttons", 4.0, 5.0)))
    elif kind == "polo":
        closure, buttons = "half_placket", int(round(rng.uniform("buttons", 2.0, 3.0)))
    elif _said(prompt, "zip") and kind in ("hoodie", "jacket", "sweatshirt", "coat", "cardigan", "long-sleeve shirt"):
        closure = "zip"
    elif (kind in ("jacket", "coat", "cardigan") and _said(prompt, "buttons")
          or kind == "jacket" and _said(prompt, "trucker")):
        closure, buttons = "buttons", int(round(rng.uniform("buttons", 4.0, 6.0)))
    elif kind in ("dress", "sleeveless dress") and ("buttons" in spec.details or _said(prompt, "buttons")):
        # a shirt dress: the placket runs from the neck to the waist seam
        closure, buttons = "buttons", int(round(rng.uniform("buttons", 4.0, 6.0)))
    if kind in ("dress", "sleeveless dress") and _said(prompt, "zip"):
        notes.append("zip: a dress is sewn without its zip (a dress's zip is at the back; not built)")
    collar = "none"
    asked = "collar" in spec.details or any(_said(prompt, w) for w in ("collar", "mandarin", "peter_pan", "turtleneck"))
    if _said(prompt, "peter_pan"):
        collar = "peter_pan"
    elif _said(prompt, "turtleneck"):
        # a tube sewn closed round the neck needs a neckline without a front opening
        collar = "turtleneck" if closure == "none" else "mandarin"
        if closure != "none":
            notes.append("turtleneck: a top with a front opening gets a mandarin stand (a turtleneck is a closed tube)")
    elif _said(prompt, "mandarin"):
        collar = "mandarin"
    elif kind in ("polo", "shirt"):
        collar = kind
    elif kind == "jacket" and _said(prompt, "trucker") and closure == "buttons":
        collar = "shirt"
    elif asked:
        collar = "shirt"
    if hood and collar != "none":
        if asked:
            notes.append("collar: a hooded top is sewn with its hood, not a collar")
        collar = "none"
    lapels = _lapels(prompt, kind, closure, open_front, hood, collar, notes)
    if lapels != "none":
        collar = "none"  # the lapels come with their own fall collar
    if kind == "vest" and collar != "none":
        notes.append("collar: a vest is sewn collarless")
        collar = "none"
    style = "puff" if _said(prompt, "puff") else "bell" if _said(prompt, "bell") else "set_in"
    if _said(prompt, "raglan"):
        style = _raglan_or_note(style, sleeve, closure, hood, collar, notes)
    if sleeve == "none" and style != "set_in":
        notes.append(f"{style} sleeves: the garment is sleeveless")
        style = "set_in"
    cuffs = sleeve == "long" and (kind == "shirt" or _said(prompt, "cuffs"))
    if _said(prompt, "cuffs") and sleeve != "long":
        notes.append("cuffs: only long sleeves get a cuff band")
    return dict(closure=closure, buttons=buttons, collar=collar, hood=hood, sleeve_style=style, cuffs=cuffs,
                lapels=lapels, neckline_v=kind == "vest")


def _lapels(prompt: str, kind: str, closure: str, open_front: bool, hood: bool, collar: str, notes: list[str]) -> str:
    """``notched``, ``peak`` or ``none``: jackets and coats have lapels unless the words ask for another neckline or
    refuse a collar; cardigans and vests when the words say lapels (or a shawl collar, sewn as notched lapels, said
    in ``notes``). Lapels asked of a garment that cannot take them are noted by pipeline.pattern.unbuilt."""
    asked = _said(prompt, "lapels")
    if kind not in LAPEL_KINDS or _said(prompt, "collarless"):
        return "none"
    if not asked and (kind not in ("jacket", "coat") or _said(prompt, "unlapelled") or _said(prompt, "trucker")):
        return "none"
    other = "a hood" if hood else f"a {collar.replace('_', ' ')} collar" if collar in (
        "mandarin", "peter_pan", "turtleneck") else "a zip front" if closure == "zip" else ""
    if not other and closure == "none" and not open_front:
        other = "a closed front"
    if other:
        if asked:
            notes.append(f"lapels: the {kind} is sewn with {other}, without lapels (lapels turn back an open, "
                         "buttoned or double-breasted front)")
        return "none"
    if _said(prompt, "shawl"):
        notes.append(f"shawl collar: the {kind} is sewn with notched lapels and a fall collar (a shawl collar's "
                     "one-piece lapel is not built)")
    return "peak" if _said(prompt, "peak") else "notched"
