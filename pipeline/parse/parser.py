"""Prompt -> GarmentSpec: the lexicon first, the sentence model only for garment words it lacks.

The prompt is split into words and scanned left to right for the longest lexicon phrase or colour name at each
position. The garment named in the first clause ("a t-shirt dress with pockets": the last garment word before
"with") decides the category; its implied values (jeans: denim, blue) fill what the prompt leaves out, then the
category's defaults fill the rest.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from pipeline.errors import UnsupportedGarment
from pipeline.parse import lexicon as lx
from pipeline.parse.colors import MODIFIERS, apply_modifier, color_name, delta_e_2000, lookup_color
from pipeline.parse.spec import CATEGORIES, GarmentSpec, NamedColor
from pipeline.parse.text import check_prompt, words

CLAUSE_WORDS = frozenset({"with", "and", "featuring", "plus", "having", "including", "over", "under", "paired"})
"""Words after which a garment word describes a part or a second item, not the garment itself."""

MAX_COLOR_WORDS = 4

NEGATIONS = frozenset({"no", "without", "not", "non", "minus"})
"""Words that remove what follows them ("a dress without pockets", "a hoodie with no hood")."""


@dataclass(frozen=True)
class Found:
    """One recognised phrase in the prompt, tokens ``start:end``."""

    kind: str
    value: object
    start: int
    end: int
    phrase: str


@dataclass(frozen=True)
class Reading:
    """A parsed prompt with how its category was found (for metrics and for the user)."""

    spec: GarmentSpec
    category_source: str
    """``lexicon`` or ``sentence model``."""
    similarity: float | None = None
    """Cosine similarity to the nearest garment example when the sentence model chose the category."""


def parse_prompt(prompt: str) -> GarmentSpec:
    """Read a garment prompt ("a navy blue knee-length skirt") into a GarmentSpec.

    Raises:
        InvalidInput: (field ``prompt``) not text, empty, or longer than 500 characters.
        UnsupportedGarment: the prompt names nothing the product makes; the message lists the categories.
    """
    return read_prompt(prompt).spec


def read_prompt(prompt: str) -> Reading:
    """``parse_prompt`` plus how the category was found."""
    text = check_prompt(prompt)
    tokens = words(text)
    found, leftover = scan(tokens)
    notes: list[str] = []
    found, refused_details = _drop_negated(tokens, found, notes)

    garment_word, source, similarity = _choose_garment(text, tokens, found, leftover, notes)
    explicit = _explicit_values(found)
    category = garment_word.category
    sleeve, category = _sleeve_and_category(category, garment_word, explicit, notes)
    if "hood" in explicit["detail"] and category in ("t-shirt", "long-sleeve shirt"):
        notes.append(f"read as a hoodie: a {category} with a hood")
        category = "hoodie"
    length = _length(category, garment_word, explicit["length"], notes)
    fit = explicit["fit"][-1] if explicit["fit"] else (garment_word.fit or "regular")
    pattern = explicit["pattern"][0] if explicit["pattern"] else (garment_word.pattern or "solid")
    material = _material(category, garment_word, explicit["material"], found)
    details = tuple(d for d in dict.fromkeys((*garment_word.details, *explicit["detail"])) if d not in refused_details)
    colors, color_given = _colors(found, garment_word, material, pattern, notes)
    ignored = [w for w in _without_phrases(leftover, lx.DESIGN_PHRASES) if w not in lx.STOPWORDS]
    if ignored and source == "lexicon":
        notes.append(f"ignored: {' '.join(ignored)}")

    spec = GarmentSpec(
        prompt=text,
        category=category,
        colors=colors,
        material=material,
        pattern=pattern,
        details=details,
        sleeve_length=sleeve,
        length=length,
        fit=fit,
        color_given=color_given,
        notes=tuple(notes),
    )
    return Reading(spec=spec, category_source=source, similarity=similarity)


def _without_phrases(words: list[str], phrases: Sequence[str]) -> list[str]:
    """``words`` with every run of consecutive words that spells one of ``phrases`` taken out."""
    split = [p.split() for p in phrases]
    out, i = [], 0
    while i < len(words):
        hit = next((len(p) for p in split if words[i : i + len(p)] == p), 0)
        if hit:
            i += hit
            continue
        out.append(words[i])
        i += 1
    return out


def scan(tokens: Sequence[str]) -> tuple[list[Found], list[str]]:
    """Greedy longest match of lexicon phrases and colour names over ``tokens``; returns (found, leftover words).

    On a tie a lexicon phrase beats a colour name ("denim" is the cloth, "denim blue" the colour).
    """
    index = lx.phrase_index()
    found: list[Found] = []
    leftover: list[str] = []
    i = 0
    while i < len(tokens):
        best: Found | None = None
        for n in range(min(lx.MAX_PHRASE_WORDS, len(tokens) - i), 0, -1):
            phrase = " ".join(tokens[i : i + n])
            entry = index.get(phrase)
            if entry is not None:
                best = Found(entry.kind, entry.value, i, i + n, phrase)
                break
        color = _match_color(tokens, i)
        if color is not None and (best is None or color.end > best.end):
            best = color
        if best is None:
            leftover.append(tokens[i])
            i += 1
            continue
        found.append(best)
        i = best.end
    return found, leftover


def _match_color(tokens: Sequence[str], i: int) -> Found | None:
    """The longest colour name at ``i``, or a modifier + colour ("pale lilac") when no name covers both."""
    for n in range(min(MAX_COLOR_WORDS, len(tokens) - i), 0, -1):
        srgb = lookup_color(tokens[i : i + n])
        if srgb is not None:
            name = color_name(tokens[i : i + n])
            return Found("color", NamedColor(name, srgb), i, i + n, " ".join(tokens[i : i + n]))
    if tokens[i] in MODIFIERS and i + 1 < len(tokens):
        base = _match_color(tokens, i + 1)
        if base is not None and base.kind == "color":
            base_color: NamedColor = base.value  # type: ignore[assignment]
            name = f"{tokens[i]} {base_color.name}"
            adjusted = NamedColor(name, apply_modifier(base_color.srgb, tokens[i]))
            return Found("color", adjusted, i, base.end, name)
    return None


def _refuse(what: str) -> UnsupportedGarment:
    return UnsupportedGarment(
        f"prompt: {what}; supported categories: {', '.join(CATEGORIES)}",
        field="prompt",
    )


def _choose_garment(
    text: str, tokens: Sequence[str], found: list[Found], leftover: list[str], notes: list[str]
) -> tuple[lx.GarmentWord, str, float | None]:
    items = [f for f in found if f.kind in ("garment", "unsupported")]
    if items:
        # "dress shoes", "a top hat": a garment word before the head noun only qualifies it.
        head = _head_item(tokens, items)
        if head.kind == "unsupported":
            raise _refuse(f"{head.phrase!r} is {head.value}, which is not a garment this product makes")
        others = [g.phrase for g in items if g.kind == "garment" and _category(g) != _category(head)]
        if others:
            notes.append(f"makes one garment, the {head.phrase}; also named: {', '.join(others)}")
        return head.value, "lexicon", None  # type: ignore[return-value]
    residual = " ".join(w for w in leftover if w not in lx.STOPWORDS)
    if not residual:
        raise _refuse(f"{text!r} names no garment")
    from pipeline.parse.semantic import nearest_category

    match = nearest_category(residual)
    if match is None:
        raise _refuse(f"{residual!r} is not a garment this product makes")
    notes.append(f"read {residual!r} as a {match.category} (like {match.example!r}, similarity {match.similarity:.2f})")
    return lx.GarmentWord(match.category), "sentence model", match.similarity  # type: ignore[arg-type]


def _drop_negated(tokens: Sequence[str], found: list[Found], notes: list[str]) -> tuple[list[Found], set[str]]:
    """``found`` without what the prompt negates ("without pockets"), and the negated details, which also
    cancel a garment word's own ("a hoodie with no hood")."""
    negated = [f for f in found if f.kind not in ("garment", "unsupported") and _negated(tokens, f)]
    if negated:
        notes.append(f"left out as asked: {', '.join(f.phrase for f in negated)}")
    refused_details = {str(f.value) for f in negated if f.kind == "detail"}
    return [f for f in found if f not in negated], refused_details


def _negated(tokens: Sequence[str], found: Found) -> bool:
    """Whether a negation stands just before ``found`` (an article may sit between: "without a hood")."""
    before = [w for w in tokens[max(0, found.start - 3) : found.start] if w not in ("a", "an", "any")]
    return bool(before) and before[-1] in NEGATIONS


def _category(found: Found) -> str:
    return found.value.category  # type: ignore[attr-defined]


def _head_item(tokens: Sequence[str], items: list[Found]) -> Found:
    """The item English makes the head noun: the last one before the first clause word, else the first."""
    clause_end = next((k for k, w in enumerate(tokens) if w in CLAUSE_WORDS), len(tokens))
    in_first_clause = [g for g in items if g.start < clause_end]
    return in_first_clause[-1] if in_first_clause else items[0]


def _explicit_values(found: list[Found]) -> dict[str, list[str]]:
    """Values the prompt states itself, by kind, in prompt order."""
    values: dict[str, list[str]] = {k: [] for k in ("material", "pattern", "detail", "sleeve", "length", "fit")}
    for f in found:
        if f.kind in values:
            values[f.kind].append(f.value)  # type: ignore[arg-type]
    return values


def _sleeve_and_category(
    category: str, garment_word: lx.GarmentWord, explicit: dict[str, list[str]], notes: list[str]
) -> tuple[str, str]:
    """Sleeve length, and the category it implies for a top ("a shirt with short sleeves" is a t-shirt)."""
    if category in lx.BOTTOMS:
        if explicit["sleeve"]:
            notes.append(f"ignored sleeves: a {category} has none")
        return "none", category
    if not explicit["sleeve"]:
        return garment_word.sleeve_length or lx.DEFAULT_SLEEVE[category], category
    sleeve = explicit["sleeve"][-1]
    if category in ("t-shirt", "long-sleeve shirt", "tank top"):
        by_sleeve = {"none": "tank top", "long": "long-sleeve shirt", "three_quarter": "long-sleeve shirt"}
        implied = by_sleeve.get(sleeve, "t-shirt")
        if implied != category:
            sleeve_words = "no" if sleeve == "none" else sleeve.replace("_", "-")
            notes.append(f"read as a {implied}: a {category} with {sleeve_words} sleeves")
            category = implied
    return sleeve, category


def _length(category: str, garment_word: lx.GarmentWord, stated: list[str], notes: list[str]) -> str:
    allowed = lx.LENGTHS_ALLOWED[category]
    for word in reversed(stated):
        length = lx.RELATIVE_LENGTH.get(word, {}).get(category, word)
        length = lx.LENGTH_TRANSLATION.get(category, {}).get(length, length)
        if length in allowed:
            return length
        notes.append(f"ignored length {word!r}: a {category} ends at one of {', '.join(allowed)}")
    if garment_word.length in allowed:
        return garment_word.length  # type: ignore[return-value]
    return lx.DEFAULT_LENGTH[category]


def _material(category: str, garment_word: lx.GarmentWord, stated: list[str], found: list[Found]) -> str:
    if stated:
        return stated[0]
    if garment_word.material:
        return garment_word.material
    for f in found:
        if f.kind == "pattern" and f.phrase in lx.PATTERN_MATERIAL:
            return lx.PATTERN_MATERIAL[f.phrase]
    return lx.DEFAULT_MATERIAL[category]


def _named(name: str) -> NamedColor:
    srgb = lookup_color(name.split())
    if srgb is None:
        raise KeyError(f"lexicon colour {name!r} is not in the colour table")
    return NamedColor(name, srgb)


def _colors(
    found: list[Found], garment_word: lx.GarmentWord, material: str, pattern: str, notes: list[str]
) -> tuple[tuple[NamedColor, ...], bool]:
    """Colours in prompt order; defaults (flagged ``color_given`` False) when the prompt names none."""
    stated: dict[str, NamedColor] = {}
    for f in found:
        if f.kind == "color":
            stated.setdefault(f.value.name, f.value)  # type: ignore[attr-defined]
    colors = list(stated.values())
    if not colors:
        if pattern != "solid":
            defaults = [_named(n) for n in lx.PATTERN_PALETTE[pattern]]
        else:
            defaults = [_named(garment_word.color or lx.DEFAULT_COLOR_BY_MATERIAL[material])]
        notes.append(f"no colour named: {', '.join(c.name for c in defaults)} by default")
        return tuple(defaults), False
    if pattern != "solid" and len(colors) == 1:
        palette = [_named(n) for n in lx.PATTERN_PALETTE[pattern]]
        contrast = max(palette, key=lambda c: delta_e_2000(c.srgb, colors[0].srgb))
        colors.append(contrast)
        notes.append(f"second colour for the {pattern}: {contrast.name}")
    return tuple(colors), True
