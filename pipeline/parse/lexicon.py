"""The hand-curated vocabulary the parser reads prompts with: words and phrases -> spec values.

Phrases are written as the normaliser leaves them: lower case, accents dropped, hyphens and slashes as spaces
("t-shirt" -> "t shirt", "3/4 sleeves" -> "3 4 sleeves"). Plurals of garment and detail nouns are added by
``phrase_index``. Every value here must be one of the vocabularies in ``pipeline.parse.spec``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache


@dataclass(frozen=True)
class GarmentWord:
    """A word that names a garment, with what it implies unless the prompt says otherwise."""

    category: str
    material: str | None = None
    pattern: str | None = None
    details: tuple[str, ...] = ()
    sleeve_length: str | None = None
    length: str | None = None
    fit: str | None = None
    color: str | None = None
    """Default colour key (see ``colors.color_table``) when the prompt names none."""
    generic_top: bool = False
    """A top whose sleeves decide the category ("a shirt with short sleeves" is a t-shirt)."""


_BIB_OVERALLS = GarmentWord("jumpsuit", material="denim", color="denim blue", sleeve_length="none", details=("straps",))

GARMENT_WORDS: dict[str, GarmentWord] = {
    # t-shirt
    "t shirt": GarmentWord("t-shirt"),
    "tshirt": GarmentWord("t-shirt"),
    "tee": GarmentWord("t-shirt"),
    "tee shirt": GarmentWord("t-shirt"),
    "baby tee": GarmentWord("t-shirt", fit="tight", length="cropped"),
    "ringer tee": GarmentWord("t-shirt"),
    "polo": GarmentWord("t-shirt", details=("collar",)),
    "polo shirt": GarmentWord("t-shirt", details=("collar",)),
    "blouse": GarmentWord("t-shirt", material="silk", generic_top=True),
    "top": GarmentWord("t-shirt", generic_top=True),
    "crop top": GarmentWord("t-shirt", length="cropped", generic_top=True),
    "short sleeve shirt": GarmentWord("t-shirt", sleeve_length="short"),
    "short sleeved shirt": GarmentWord("t-shirt", sleeve_length="short"),
    # long-sleeve shirt
    "shirt": GarmentWord("long-sleeve shirt", generic_top=True),
    "long sleeve shirt": GarmentWord("long-sleeve shirt", sleeve_length="long"),
    "long sleeved shirt": GarmentWord("long-sleeve shirt", sleeve_length="long"),
    "long sleeve top": GarmentWord("long-sleeve shirt", sleeve_length="long"),
    "long sleeve tee": GarmentWord("long-sleeve shirt", sleeve_length="long"),
    "long sleeve t shirt": GarmentWord("long-sleeve shirt", sleeve_length="long"),
    "longsleeve": GarmentWord("long-sleeve shirt", sleeve_length="long"),
    "button down": GarmentWord("long-sleeve shirt", details=("buttons", "collar")),
    "button up": GarmentWord("long-sleeve shirt", details=("buttons", "collar")),
    "button down shirt": GarmentWord("long-sleeve shirt", details=("buttons", "collar")),
    "button up shirt": GarmentWord("long-sleeve shirt", details=("buttons", "collar")),
    "dress shirt": GarmentWord("long-sleeve shirt", details=("buttons", "collar")),
    "oxford shirt": GarmentWord("long-sleeve shirt", details=("buttons", "collar")),
    "flannel shirt": GarmentWord("long-sleeve shirt", material="wool", details=("buttons", "collar")),
    "sweater": GarmentWord("long-sleeve shirt", material="knit", sleeve_length="long"),
    "jumper": GarmentWord("long-sleeve shirt", material="knit", sleeve_length="long"),
    "pullover": GarmentWord("long-sleeve shirt", material="knit", sleeve_length="long"),
    "turtleneck": GarmentWord("long-sleeve shirt", material="knit", sleeve_length="long", details=("collar",)),
    "cardigan": GarmentWord("long-sleeve shirt", material="knit", sleeve_length="long", details=("buttons",)),
    "sweatshirt": GarmentWord("long-sleeve shirt", material="fleece", sleeve_length="long", details=("cuffs",)),
    "crewneck": GarmentWord("long-sleeve shirt", material="fleece", sleeve_length="long"),
    # tank top
    "tank": GarmentWord("tank top", sleeve_length="none"),
    "tank top": GarmentWord("tank top", sleeve_length="none"),
    "vest top": GarmentWord("tank top", sleeve_length="none"),
    # a waistcoat is sewn as the tank top's bodice made a vest (pipeline.pattern.design); without these words the
    # sentence model read "a double-breasted waistcoat" as a skirt and "a black waistcoat" as a long-sleeve shirt
    "vest": GarmentWord("tank top", sleeve_length="none"),
    "waistcoat": GarmentWord("tank top", sleeve_length="none"),
    "gilet": GarmentWord("tank top", sleeve_length="none"),
    "singlet": GarmentWord("tank top", sleeve_length="none"),
    "muscle tee": GarmentWord("tank top", sleeve_length="none"),
    "camisole": GarmentWord("tank top", material="silk", sleeve_length="none", details=("straps",)),
    "cami": GarmentWord("tank top", material="silk", sleeve_length="none", details=("straps",)),
    "halter top": GarmentWord("tank top", sleeve_length="none", details=("straps",)),
    "halterneck top": GarmentWord("tank top", sleeve_length="none", details=("straps",)),
    "halter neck top": GarmentWord("tank top", sleeve_length="none", details=("straps",)),
    "tube top": GarmentWord("tank top", sleeve_length="none", length="cropped"),
    # hoodie
    "hoodie": GarmentWord("hoodie", material="knit", sleeve_length="long", details=("hood",)),
    "hoody": GarmentWord("hoodie", material="knit", sleeve_length="long", details=("hood",)),
    "hooded sweatshirt": GarmentWord("hoodie", material="fleece", sleeve_length="long", details=("hood",)),
    "hooded sweater": GarmentWord("hoodie", material="knit", sleeve_length="long", details=("hood",)),
    "hooded top": GarmentWord("hoodie", material="knit", sleeve_length="long", details=("hood",)),
    "zip hoodie": GarmentWord("hoodie", material="knit", sleeve_length="long", details=("hood", "zipper")),
    "zip up hoodie": GarmentWord("hoodie", material="knit", sleeve_length="long", details=("hood", "zipper")),
    # dress
    "dress": GarmentWord("dress"),
    "frock": GarmentWord("dress"),
    "gown": GarmentWord("dress", material="satin", length="floor", sleeve_length="none"),
    "evening gown": GarmentWord("dress", material="satin", length="floor", sleeve_length="none"),
    "ball gown": GarmentWord("dress", material="satin", length="floor", sleeve_length="none", fit="loose"),
    "evening dress": GarmentWord("dress", material="satin", length="floor"),
    "sundress": GarmentWord("dress", sleeve_length="none", details=("straps",), length="knee"),
    "sun dress": GarmentWord("dress", sleeve_length="none", details=("straps",), length="knee"),
    "slip dress": GarmentWord("dress", material="silk", sleeve_length="none", details=("straps",), length="midi"),
    "shirtdress": GarmentWord("dress", details=("buttons", "collar")),
    "shirt dress": GarmentWord("dress", details=("buttons", "collar")),
    "maxi dress": GarmentWord("dress", length="ankle"),
    "midi dress": GarmentWord("dress", length="midi"),
    "mini dress": GarmentWord("dress", length="mini"),
    "minidress": GarmentWord("dress", length="mini"),
    "skater dress": GarmentWord("dress", length="above_knee"),
    "cocktail dress": GarmentWord("dress", length="above_knee", sleeve_length="none"),
    "sheath dress": GarmentWord("dress", fit="tight", length="knee"),
    "bodycon dress": GarmentWord("dress", fit="tight", length="above_knee"),
    "wrap dress": GarmentWord("dress", length="knee"),
    "tea dress": GarmentWord("dress", length="midi", pattern="floral"),
    "sweater dress": GarmentWord("dress", material="knit", sleeve_length="long"),
    "jumper dress": GarmentWord("dress", material="knit", sleeve_length="none"),
    "pinafore": GarmentWord("dress", material="denim", sleeve_length="none", details=("straps",)),
    "pinafore dress": GarmentWord("dress", material="denim", sleeve_length="none", details=("straps",)),
    "tunic": GarmentWord("dress", length="above_knee"),
    "kaftan": GarmentWord("dress", material="chiffon", length="ankle", fit="loose", sleeve_length="elbow"),
    "caftan": GarmentWord("dress", material="chiffon", length="ankle", fit="loose", sleeve_length="elbow"),
    # skirt
    "skirt": GarmentWord("skirt"),
    "miniskirt": GarmentWord("skirt", length="mini"),
    "mini skirt": GarmentWord("skirt", length="mini"),
    "midi skirt": GarmentWord("skirt", length="midi"),
    "maxi skirt": GarmentWord("skirt", length="ankle"),
    "pencil skirt": GarmentWord("skirt", fit="tight", length="knee"),
    "a line skirt": GarmentWord("skirt", length="knee"),
    "skater skirt": GarmentWord("skirt", length="mini", fit="loose"),
    "tennis skirt": GarmentWord("skirt", length="mini", details=("pleats",)),
    "tutu": GarmentWord("skirt", material="chiffon", length="mini", fit="loose", details=("ruffles",)),
    "kilt": GarmentWord("skirt", material="wool", pattern="plaid", details=("pleats",), length="knee"),
    "sarong": GarmentWord("skirt", material="silk", length="ankle"),
    # trousers
    "trousers": GarmentWord("trousers"),
    "trouser": GarmentWord("trousers"),
    "pants": GarmentWord("trousers"),
    "pant": GarmentWord("trousers"),
    "jeans": GarmentWord("trousers", material="denim", color="denim blue"),
    "skinny jeans": GarmentWord("trousers", material="denim", color="denim blue", fit="tight"),
    "jeggings": GarmentWord("trousers", material="denim", color="denim blue", fit="tight"),
    "slacks": GarmentWord("trousers", material="wool"),
    "chinos": GarmentWord("trousers", material="cotton", color="khaki"),
    "khakis": GarmentWord("trousers", material="cotton", color="khaki"),
    "joggers": GarmentWord("trousers", material="fleece", details=("cuffs", "waistband")),
    "sweatpants": GarmentWord("trousers", material="fleece", details=("waistband",)),
    "track pants": GarmentWord("trousers", material="polyester", details=("waistband",)),
    "trackpants": GarmentWord("trousers", material="polyester", details=("waistband",)),
    "leggings": GarmentWord("trousers", material="knit", fit="tight"),
    "culottes": GarmentWord("trousers", length="midi", fit="loose"),
    "capris": GarmentWord("trousers", length="midi"),
    "capri pants": GarmentWord("trousers", length="midi"),
    "cargo pants": GarmentWord("trousers", details=("pockets",)),
    "cargo trousers": GarmentWord("trousers", details=("pockets",)),
    "cargos": GarmentWord("trousers", details=("pockets",)),
    "palazzo pants": GarmentWord("trousers", fit="loose", length="floor"),
    "wide leg trousers": GarmentWord("trousers", fit="loose"),
    "wide leg pants": GarmentWord("trousers", fit="loose"),
    "bell bottoms": GarmentWord("trousers", material="denim", fit="loose", length="floor"),
    "flares": GarmentWord("trousers", fit="loose", length="floor"),
    "corduroys": GarmentWord("trousers", material="corduroy"),
    "cords": GarmentWord("trousers", material="corduroy"),
    # shorts
    "shorts": GarmentWord("shorts"),
    "short pants": GarmentWord("shorts"),
    "board shorts": GarmentWord("shorts", material="polyester", length="knee"),
    "boardshorts": GarmentWord("shorts", material="polyester", length="knee"),
    "bermuda shorts": GarmentWord("shorts", length="knee"),
    "bermudas": GarmentWord("shorts", length="knee"),
    "hot pants": GarmentWord("shorts", length="mini", fit="tight"),
    "hotpants": GarmentWord("shorts", length="mini", fit="tight"),
    "cutoffs": GarmentWord("shorts", material="denim", color="denim blue", length="mini"),
    "denim shorts": GarmentWord("shorts", material="denim", color="denim blue"),
    "jorts": GarmentWord("shorts", material="denim", color="denim blue", length="knee"),
    "cycling shorts": GarmentWord("shorts", material="polyester", fit="tight", length="above_knee"),
    "bike shorts": GarmentWord("shorts", material="polyester", fit="tight", length="above_knee"),
    # jumpsuit
    "jumpsuit": GarmentWord("jumpsuit"),
    "overalls": _BIB_OVERALLS,
    "overall": _BIB_OVERALLS,
    "dungarees": _BIB_OVERALLS,
    "boiler suit": GarmentWord("jumpsuit", sleeve_length="long", details=("zipper", "pockets")),
    "boilersuit": GarmentWord("jumpsuit", sleeve_length="long", details=("zipper", "pockets")),
    "coveralls": GarmentWord("jumpsuit", sleeve_length="long", details=("zipper", "pockets")),
    "flight suit": GarmentWord("jumpsuit", sleeve_length="long", details=("zipper", "pockets")),
    "romper": GarmentWord("jumpsuit", length="above_knee", sleeve_length="short"),
    "playsuit": GarmentWord("jumpsuit", length="above_knee", sleeve_length="short"),
    "onesie": GarmentWord("jumpsuit", material="fleece", sleeve_length="long", details=("zipper", "hood")),
    "catsuit": GarmentWord("jumpsuit", fit="tight", sleeve_length="long", material="polyester"),
    "unitard": GarmentWord("jumpsuit", fit="tight", sleeve_length="none", material="polyester"),
}

MATERIAL_WORDS: dict[str, str] = {
    "cotton": "cotton",
    "organic cotton": "cotton",
    "poplin": "cotton",
    "canvas": "cotton",
    "twill": "cotton",
    "chambray": "cotton",
    "denim": "denim",
    "jean": "denim",
    "knit": "knit",
    "knitted": "knit",
    "knitwear": "knit",
    "jersey": "knit",
    "ribbed": "knit",
    "rib knit": "knit",
    "cable knit": "knit",
    "crochet": "knit",
    "crocheted": "knit",
    "silk": "silk",
    "silky": "silk",
    "satin": "satin",
    "sateen": "satin",
    "linen": "linen",
    "wool": "wool",
    "woolen": "wool",
    "woollen": "wool",
    "wool blend": "wool",
    "merino": "wool",
    "cashmere": "wool",
    "tweed": "wool",
    "flannel": "wool",
    "leather": "leather",
    "faux leather": "leather",
    "vegan leather": "leather",
    "pleather": "leather",
    "suede": "leather",
    "lace": "lace",
    "lacy": "lace",
    "corduroy": "corduroy",
    "polyester": "polyester",
    "nylon": "polyester",
    "spandex": "polyester",
    "lycra": "polyester",
    "synthetic": "polyester",
    "velvet": "velvet",
    "velour": "velvet",
    "velveteen": "velvet",
    "chiffon": "chiffon",
    "tulle": "chiffon",
    "organza": "chiffon",
    "georgette": "chiffon",
    "fleece": "fleece",
    "sherpa": "fleece",
}

PATTERN_WORDS: dict[str, str] = {
    "solid": "solid",
    "plain": "solid",
    "solid color": "solid",
    "solid colour": "solid",
    "striped": "stripes",
    "stripes": "stripes",
    "stripe": "stripes",
    "stripy": "stripes",
    "pinstripe": "stripes",
    "pinstriped": "stripes",
    "pin striped": "stripes",
    "breton": "stripes",
    "plaid": "plaid",
    "tartan": "plaid",
    "checked": "checks",
    "checkered": "checks",
    "chequered": "checks",
    "checkerboard": "checks",
    "check": "checks",
    "checks": "checks",
    "gingham": "checks",
    "houndstooth": "checks",
    "polka dot": "polka dots",
    "polka dots": "polka dots",
    "polka dotted": "polka dots",
    "polkadot": "polka dots",
    "dotted": "polka dots",
    "spotted": "polka dots",
    "dots": "polka dots",
    "spots": "polka dots",
    "floral": "floral",
    "flowered": "floral",
    "flowery": "floral",
    "flower print": "floral",
    "flowers": "floral",
    "botanical": "floral",
    "camo": "camouflage",
    "camouflage": "camouflage",
}

PATTERN_MATERIAL: dict[str, str] = {"tartan": "wool"}
"""Pattern words that bring their cloth ("tartan" is woven wool; "plaid" alone says nothing of the cloth)."""

DETAIL_WORDS: dict[str, str] = {
    "pocket": "pockets",
    "cargo pocket": "pockets",
    "cargo": "pockets",
    "front pocket": "pockets",
    "kangaroo pocket": "pockets",
    "patch pocket": "pockets",
    "pleat": "pleats",
    "pleated": "pleats",
    "ruffle": "ruffles",
    "ruffled": "ruffles",
    "frill": "ruffles",
    "frilly": "ruffles",
    "frilled": "ruffles",
    "flounce": "ruffles",
    "button": "buttons",
    "buttoned": "buttons",
    "button front": "buttons",
    "zipper": "zipper",
    "zip": "zipper",
    "zipped": "zipper",
    "zip up": "zipper",
    "hood": "hood",
    "hooded": "hood",
    "collar": "collar",
    "collared": "collar",
    "peter pan collar": "collar",
    # a tailored garment's lapels come with their collar (pipeline.pattern.library.lapels)
    "lapel": "collar",
    "notched lapel": "collar",
    "notch lapel": "collar",
    "peak lapel": "collar",
    "peaked lapel": "collar",
    "shawl collar": "collar",
    "shawl lapel": "collar",
    "belt": "belt",
    "belted": "belt",
    "sash": "belt",
    "strap": "straps",
    "strappy": "straps",
    "spaghetti strap": "straps",
    "shoulder strap": "straps",
    "halter": "straps",
    "halterneck": "straps",
    "cuff": "cuffs",
    "cuffed": "cuffs",
    "waistband": "waistband",
    "elastic waist": "waistband",
    "drawstring": "waistband",
    "drawstring waist": "waistband",
    "seam": "seams",
    "topstitching": "seams",
    "stitching": "seams",
    "lace trim": "lace trim",
    "lace trimmed": "lace trim",
    "lace edging": "lace trim",
    "lace edged": "lace trim",
}

SLEEVE_WORDS: dict[str, str] = {
    "sleeveless": "none",
    "strapless": "none",
    "no sleeves": "none",
    "without sleeves": "none",
    "cap sleeve": "cap",
    "cap sleeved": "cap",
    "short sleeve": "short",
    "short sleeved": "short",
    "elbow sleeve": "elbow",
    "elbow length sleeve": "elbow",
    "half sleeve": "elbow",
    "half sleeved": "elbow",
    "three quarter sleeve": "three_quarter",
    "three quarter length sleeve": "three_quarter",
    "3 4 sleeve": "three_quarter",
    "3 4 length sleeve": "three_quarter",
    "long sleeve": "long",
    "long sleeved": "long",
    "full sleeve": "long",
    "full sleeved": "long",
}

LENGTH_WORDS: dict[str, str] = {
    "cropped": "cropped",
    "crop": "cropped",
    "waist length": "waist",
    "hip length": "hip",
    "mini": "mini",
    "micro": "mini",
    "above the knee": "above_knee",
    "above knee": "above_knee",
    "knee length": "knee",
    "knee": "knee",
    "midi": "midi",
    "mid calf": "midi",
    "calf length": "midi",
    "tea length": "midi",
    "ankle length": "ankle",
    "maxi": "ankle",
    "full length": "ankle",
    "floor length": "floor",
    "floor sweeping": "floor",
    "floor grazing": "floor",
    # Relative words: their meaning depends on the garment; resolved by the parser.
    "short": "short",
    "long": "long",
}

FIT_WORDS: dict[str, str] = {
    "loose": "loose",
    "loose fitting": "loose",
    "loose fit": "loose",
    "oversized": "loose",
    "baggy": "loose",
    "relaxed": "loose",
    "relaxed fit": "loose",
    "flowy": "loose",
    "flowing": "loose",
    "billowy": "loose",
    "wide leg": "loose",
    "boxy": "loose",
    "skinny": "tight",
    "tight": "tight",
    "tight fitting": "tight",
    "fitted": "tight",
    "slim": "tight",
    "slim fit": "tight",
    "form fitting": "tight",
    "figure hugging": "tight",
    "bodycon": "tight",
    "snug": "tight",
    "regular": "regular",
    "regular fit": "regular",
    "straight": "regular",
    "straight leg": "regular",
    "classic fit": "regular",
}

UNSUPPORTED_WORDS: dict[str, str] = {
    "hat": "headwear",
    "cap": "headwear",
    "baseball cap": "headwear",
    "top hat": "headwear",
    "bikini top": "swimwear",
    "beanie": "headwear",
    "beret": "headwear",
    "helmet": "headwear",
    "shoe": "footwear",
    "shoes": "footwear",
    "pair of shoes": "footwear",
    "boot": "footwear",
    "sneaker": "footwear",
    "sandal": "footwear",
    "heels": "footwear",
    "sock": "footwear",
    "glove": "accessories",
    "scarf": "accessories",
    "tie": "accessories",
    "bag": "accessories",
    "handbag": "accessories",
    "backpack": "accessories",
    "purse": "accessories",
    "wallet": "accessories",
    "necklace": "jewellery",
    "ring": "jewellery",
    "bracelet": "jewellery",
    "earring": "jewellery",
    "watch": "jewellery",
    "sunglasses": "accessories",
    "glasses": "accessories",
    "bra": "underwear",
    "underwear": "underwear",
    "briefs": "underwear",
    "boxers": "underwear",
    "panties": "underwear",
    "bikini": "swimwear",
    "swimsuit": "swimwear",
}
"""Things people wear that the product does not make; named in the refusal so the user knows why."""

# Category defaults: what a garment is when the prompt says nothing more.
DEFAULT_SLEEVE: dict[str, str] = {
    "t-shirt": "short",
    "long-sleeve shirt": "long",
    "tank top": "none",
    "hoodie": "long",
    "dress": "short",
    "skirt": "none",
    "trousers": "none",
    "shorts": "none",
    "jumpsuit": "none",
}
DEFAULT_LENGTH: dict[str, str] = {
    "t-shirt": "hip",
    "long-sleeve shirt": "hip",
    "tank top": "hip",
    "hoodie": "hip",
    "dress": "knee",
    "skirt": "knee",
    "trousers": "ankle",
    "shorts": "above_knee",
    "jumpsuit": "ankle",
}
DEFAULT_MATERIAL: dict[str, str] = {
    "t-shirt": "cotton",
    "long-sleeve shirt": "cotton",
    "tank top": "cotton",
    "hoodie": "knit",
    "dress": "cotton",
    "skirt": "cotton",
    "trousers": "cotton",
    "shorts": "cotton",
    "jumpsuit": "cotton",
}
DEFAULT_COLOR_BY_MATERIAL: dict[str, str] = {
    "cotton": "white",
    "denim": "denim blue",
    "knit": "heather grey",
    "silk": "ivory",
    "satin": "black",
    "linen": "beige",
    "wool": "charcoal",
    "leather": "black",
    "lace": "white",
    "corduroy": "camel",
    "polyester": "navy",
    "velvet": "burgundy",
    "chiffon": "blush",
    "fleece": "grey",
}
"""Colour names (see ``colors.color_table``) for a prompt that names no colour."""
PATTERN_PALETTE: dict[str, tuple[str, ...]] = {
    "stripes": ("navy", "white"),
    "plaid": ("firebrick", "dark green", "navy"),
    "checks": ("black", "white"),
    "polka dots": ("navy", "white"),
    "floral": ("white", "pale violet red", "sea green"),
    "camouflage": ("olive green", "khaki", "saddle brown"),
}
"""Colours a patterned garment gets when the prompt names none (the first is the ground colour)."""

TOPS: frozenset[str] = frozenset({"t-shirt", "long-sleeve shirt", "tank top", "hoodie"})
BOTTOMS: frozenset[str] = frozenset({"skirt", "trousers", "shorts"})
LENGTHS_ALLOWED: dict[str, tuple[str, ...]] = {
    **{c: ("cropped", "waist", "hip") for c in TOPS},
    "dress": ("mini", "above_knee", "knee", "midi", "ankle", "floor"),
    "skirt": ("mini", "above_knee", "knee", "midi", "ankle", "floor"),
    "trousers": ("knee", "midi", "ankle", "floor"),
    "shorts": ("mini", "above_knee", "knee"),
    "jumpsuit": ("mini", "above_knee", "knee", "midi", "ankle", "floor"),
}
"""Hem positions that make sense per category; others are ignored with a note."""

RELATIVE_LENGTH: dict[str, dict[str, str]] = {
    "short": {
        **{c: "cropped" for c in TOPS},
        "dress": "above_knee",
        "skirt": "above_knee",
        "shorts": "mini",
        "jumpsuit": "above_knee",
    },
    "long": {"dress": "ankle", "skirt": "ankle", "trousers": "ankle", "jumpsuit": "ankle"},
}
"""What "short" and "long" mean for each category (absent: ignored)."""

LENGTH_TRANSLATION: dict[str, dict[str, str]] = {
    "trousers": {"cropped": "midi"},
}
"""Length words that mean another hem for this category ("cropped trousers" end at mid-calf)."""

DESIGN_PHRASES: tuple[str, ...] = ("off the shoulders", "off the shoulder", "off shoulders", "off shoulder", "bardot",
                                   "puff sleeves", "puff sleeve", "bell sleeves", "bell sleeve", "raglan", "wrap",
                                   "full circle", "half circle", "semi circle", "circle", "tiered", "tiers", "tier",
                                   "gathered", "gathers", "dirndl", "skater")
"""Phrases no spec field takes that the pattern design reads from the prompt itself (pipeline.pattern.design: the
off-shoulder neckline, the sleeve styles, the wrap skirt, a skirt's or dress's full skirt; one it does not sew on
the garment asked for gets its own note from pipeline.pattern.unbuilt); they are not reported as ignored. Longest
first: the parser drops the first that fits."""

STOPWORDS: frozenset[str] = frozenset(
    "a an the and or with without of in on for to by from that this some my me i want make please "
    "made style styled styles type kind look looking inspired like very really pair set piece one "
    "new nice cute pretty beautiful simple classic casual summer winter spring autumn fall warm cool "
    "women womens woman men mens man girls boys kids unisex lady ladies s no not non minus but also just only "
    "print printed pattern patterned fabric material colour color coloured colored tone shade cozy cosy soft".split()
)
"""Words that carry nothing for the spec; anything else left over is reported in the notes."""


@dataclass(frozen=True)
class Entry:
    """One lexicon phrase: which kind of spec value it sets, and the value."""

    kind: str
    """garment | material | pattern | detail | sleeve | length | fit | unsupported"""
    value: object
    phrase: str = field(default="", compare=False)


def _plurals(phrase: str) -> tuple[str, ...]:
    """The phrase and its plural on the last word (dress -> dresses, pocket -> pockets)."""
    head, _, last = phrase.rpartition(" ")
    if last.endswith(("s", "x", "ch", "sh")):
        plural = last + "es"
    else:
        plural = last + "s"
    return (phrase, f"{head} {plural}".strip())


@lru_cache(maxsize=1)
def phrase_index() -> dict[str, Entry]:
    """Every lexicon phrase (and plural) -> its Entry. Earlier tables win on a clash of derived plurals."""
    index: dict[str, Entry] = {}
    tables: list[tuple[str, dict[str, object], bool]] = [
        ("garment", dict(GARMENT_WORDS), True),
        ("sleeve", dict(SLEEVE_WORDS), True),
        ("detail", dict(DETAIL_WORDS), True),
        ("material", dict(MATERIAL_WORDS), False),
        ("pattern", dict(PATTERN_WORDS), False),
        ("length", dict(LENGTH_WORDS), False),
        ("fit", dict(FIT_WORDS), False),
        ("unsupported", dict(UNSUPPORTED_WORDS), True),
    ]
    for kind, table, pluralise in tables:
        for phrase, value in table.items():
            if phrase in index:
                raise RuntimeError(f"lexicon phrase {phrase!r} is listed twice ({index[phrase].kind}, {kind})")
            index[phrase] = Entry(kind, value, phrase)
    for kind, table, pluralise in tables:
        if not pluralise:
            continue
        for phrase, value in table.items():
            for form in _plurals(phrase)[1:]:
                index.setdefault(form, Entry(kind, value, form))
    return index


MAX_PHRASE_WORDS = max(len(p.split()) for p in phrase_index())
