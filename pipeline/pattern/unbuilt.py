"""The prompt's garment features that the sewing does not build, each said in the design's notes with what was
made instead (the project's rule: what cannot be honoured goes into ``notes``, never silently dropped).

Two kinds of words are checked. The spec's details (pockets, ruffles, belt, ...) count only when the prompt says
one of the lexicon's own words for them: a detail that comes with a garment word (a sweatshirt's cuffs, a
cardigan's buttons) is the garment's usual make, not something the user asked for, and a detail the prompt
refuses ("without pockets") is already gone from the spec. Then words the spec has no detail for (halter or
off-shoulder where it is not cut, cold-shoulder, kangaroo pocket, wrap, double-breasted, tie-front), matched here,
unless negated just before.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from pipeline.parse.lexicon import DETAIL_WORDS
from pipeline.parse.spec import GarmentSpec
from pipeline.pattern.design import FULL_SKIRT_WORDS, FULL_SKIRTS

if TYPE_CHECKING:
    from pipeline.pattern.design import GarmentDesign

POUCH_SEWN = ("a pouch pocket is sewn across the belly of hoodies and sweatshirts that are not cropped, split in two "
              "by a zip")
POCKETS_SEWN = ("pockets are sewn on trousers, shorts, jumpsuits, overalls and the chests of shirts, t-shirts and polos; "
                + POUCH_SEWN)
BELT_SEWN = ("a belt is sewn round the waist of coats, jackets, cardigans and dresses that reach below it; trousers', "
             "skirts' and jumpsuits' belt loops and a belt through them are not built")
_NEGATION = re.compile(r"\b(no|without|not|minus)\s+(a\s+|an\s+|any\s+|the\s+)?$")


@dataclass(frozen=True)
class Feature:
    """A garment feature a prompt may name: ``built`` tells whether the design sews it, ``instead`` what the
    design makes in its place (the note's text after ``<name>: ``)."""

    name: str
    built: Callable[["GarmentDesign"], bool]
    instead: Callable[["GarmentDesign"], str]
    detail: str | None = None
    """The spec's detail it is (asked when the prompt says one of the lexicon's words for it)."""
    words: str | None = None
    """A regex over the lower-cased prompt, for features the spec has no detail for."""
    said_by: tuple[str, ...] = ()
    """Prefixes of notes the design already makes about it (then it is not said twice)."""


def _the(d: GarmentDesign, verb: str = "is") -> str:
    """"the <kind> is" (or "are": trousers, jeans, shorts and overalls are plural)."""
    plural = d.kind.split()[-1] in ("trousers", "jeans", "shorts", "overalls")
    return f"the {d.kind} {({'is': 'are', 'has': 'have'}[verb] if plural else verb)}"


def _front(d: GarmentDesign) -> str:
    """How the design's front is made, in words."""
    if d.closure == "buttons":
        return f"a button placket with {d.buttons} buttons"
    if d.closure == "double_breasted":
        return f"a double-breasted front with {d.buttons} buttons"
    if d.closure == "half_placket":
        return f"a polo placket with {d.buttons} buttons"
    if d.closure == "zip":
        return "a zip front"
    if d.open_front:
        return "an open front"
    if d.category in ("skirt", "trousers", "shorts"):
        return "a plain waistband"
    return "a closed pullover front"


def _shoulders(d: GarmentDesign) -> str:
    if d.straps == "spaghetti":
        return "spaghetti straps over the shoulders"
    if d.straps == "halter":
        return "a halter strap round the back of the neck"
    if d.straps == "bib":
        return "a bib on straps over the shoulders"
    if d.sleeve == "none":
        return "shoulder straps sewn to the back at the shoulders"
    return f"{d.sleeve.replace('_', '-')} sleeves"


LAPELS_SEWN = "lapels are cut on jackets, coats, cardigans and vests with an open, buttoned or double-breasted front"


def _neck(d: GarmentDesign) -> str:
    """How the design's neckline is made, in words."""
    if d.lapels != "none":
        return f"with {d.lapels} lapels and a fall collar"
    if d.hood:
        return "with a hood"
    if d.collar != "none":
        return f"with a {d.collar.replace('_', ' ')} collar, without lapels"
    if d.neckline == "off_shoulder":
        return "with an off-shoulder neckline, without lapels"
    return f"with a {d.neckline} neckline, without lapels"


OFF_SHOULDER_SEWN = ("an off-shoulder neckline is cut on t-shirts, tops, blouses, sweaters, sweatshirts and dresses: "
                     "pullovers without a collar, placket or hood")


def _off_shoulder_instead(d: GarmentDesign) -> str:
    """What a garment asked off-shoulder that its design does not cut is sewn with, in words."""
    if d.category in ("skirt", "trousers", "shorts"):
        return f"not cut: {_the(d)} sewn from the waist down, with no neckline ({OFF_SHOULDER_SEWN})"
    return f"{_the(d)} sewn {_neck(d)} and {_shoulders(d)} ({OFF_SHOULDER_SEWN})"


def _never(d: GarmentDesign) -> bool:
    return False


FEATURES: tuple[Feature, ...] = (
    Feature("halter", lambda d: d.straps == "halter", lambda d: f"{_the(d)} cut with a {d.neckline} neckline and "
            f"{_shoulders(d)} (a halter is cut on tank tops, sleeveless dresses and dresses)",
            words=r"\bhalter(s|[- ]?necks?|[- ]?necked)?\b"),
    Feature("off-shoulder", lambda d: d.neckline == "off_shoulder", lambda d: _off_shoulder_instead(d), words=r"\boff[- ](the[- ])?shoulders?\b|\bbardot\b"),
    Feature("cold-shoulder", _never, lambda d: f"{_the(d)} sewn {_neck(d)}, its shoulders covered (cold-shoulder "
            "cut-outs are not built; an off-shoulder neckline is)", words=r"\bcold[- ]shoulders?\b"),
    Feature("kangaroo pocket", lambda d: d.pockets == "pouch", lambda d: f"{_the(d)} sewn without it, with "
            f"{_front(d)} ({POUCH_SEWN})", words=r"\b(kangaroo|pouch|muff)[- ]pockets?\b"),
    Feature("pockets", lambda d: d.pockets != "none", lambda d: f"{_the(d)} sewn without pockets ({POCKETS_SEWN})",
            detail="pockets", said_by=("cargo", "kangaroo")),
    Feature("full skirt", lambda d: d.skirt in FULL_SKIRTS, lambda d: f"{_the(d)} sewn without it (circle, "
            "half-circle, gathered and tiered skirts are cut on skirts and dresses)",
            words=FULL_SKIRT_WORDS),
    Feature("ruffles", lambda d: d.skirt == "tiered", lambda d: f"not sewn (no ruffle or flounce panel): "
            f"{_the(d)} plain; the embedded guide paints ruffles on it", detail="ruffles"),
    Feature("wrap", lambda d: d.skirt == "wrap" and d.category == "skirt", lambda d: f"{_the(d)} sewn closed, with "
            f"{_front(d)} (crossing wrap fronts are built for skirts and for dresses' skirts)",
            words=r"\bwrap(s|ped|[- ]around|[- ]over)?\b", said_by=("wrap",)),
    Feature("double-breasted", lambda d: d.closure == "double_breasted", lambda d: f"{_the(d)} sewn with "
            f"{_front(d)} (overlapping fronts with two rows of buttons are cut for jackets, coats and vests)",
            words=r"\bdouble[- ]?breasted\b"),
    Feature("tie-front", _never, lambda d: f"{_the(d)} sewn without the tie, with {_front(d)} (tie ends are not "
            "built)", words=r"\b(tie|tied)[- ]?(front|waist|neck|up)\b|\b(front|self)[- ]tie\b"),
    Feature("belt", lambda d: d.belt, lambda d: f"{_the(d)} sewn without it ({BELT_SEWN})", detail="belt"),
    Feature("lace trim", _never, lambda d: f"not sewn (lace is not a panel here): the embedded guide paints it on the "
            f"{d.kind}'s edges", detail="lace trim"),
    Feature("pleats", lambda d: d.pleats > 0, lambda d: f"{_the(d)} sewn without pleats (pleats are folded in "
            "skirts and dresses)", detail="pleats", said_by=("pleats",)),
    Feature("buttons", lambda d: d.buttons > 0, lambda d: f"{_the(d)} sewn without buttons, with {_front(d)}",
            detail="buttons", said_by=("collar, hood, closure", "closure", "buttons")),
    Feature("zip", lambda d: d.closure == "zip", lambda d: f"{_the(d)} sewn without a zip, with {_front(d)}",
            detail="zipper", said_by=("zip", "collar, hood, closure", "closure")),
    Feature("hood", lambda d: d.hood, lambda d: f"{_the(d)} sewn without a hood", detail="hood",
            said_by=("hood", "collar, hood")),
    Feature("collar", lambda d: d.collar != "none" or d.lapels != "none", lambda d: f"{_the(d)} sewn collarless",
            detail="collar", said_by=("collar", "lapels", "peak lapels", "shawl collar")),
    Feature("shawl collar", _never, lambda d: f"{_the(d)} sewn {_neck(d)} (a shawl collar's one-piece lapel is not "
            "built)", words=r"\bshawl[- ]?(collar|lapel)s?\b", said_by=("lapels",)),
    Feature("peak lapels", lambda d: d.lapels == "peak", lambda d: f"{_the(d)} sewn {_neck(d)} ({LAPELS_SEWN})",
            words=r"\bpeak(ed)?[- ]lapels?\b", said_by=("lapels",)),
    Feature("lapels", lambda d: d.lapels != "none", lambda d: f"{_the(d)} sewn {_neck(d)} ({LAPELS_SEWN})",
            words=r"\blapels?\b", said_by=("peak lapels", "shawl collar")),
    Feature("straps", lambda d: d.straps != "none" or d.sleeve == "none", lambda d: f"{_the(d)} sewn with "
            f"{_shoulders(d)}", detail="straps", said_by=("straps", "strapless", "spaghetti", "halter")),
    Feature("cuffs", lambda d: d.cuffs, lambda d: f"{_the(d)} sewn without cuffs", detail="cuffs",
            said_by=("cuffs",)),
    Feature("waistband", lambda d: d.category in ("skirt", "trousers", "shorts", "jumpsuit") or (
        d.category == "dress" and (d.pleats > 0 or d.skirt in FULL_SKIRTS)), lambda d: f"{_the(d)} sewn without a waistband",
        detail="waistband"),
)
"""Every detail of the spec's vocabulary but ``seams`` (every sewn garment has them), and the words beside them."""


def _detail_regex(detail: str) -> str:
    words = sorted((w for w, d in DETAIL_WORDS.items() if d == detail), key=len, reverse=True)
    return r"\b(" + "|".join(re.escape(w).replace(r"\ ", r"[- ]?") for w in words) + r")(s|es)?\b"


def _said(prompt: str, regex: str) -> bool:
    """Whether ``regex`` matches the prompt somewhere not just after a negation ("no", "without a")."""
    return any(not _NEGATION.search(prompt[:m.start()]) for m in re.finditer(regex, prompt))


def negated_match(prompt: str, regex: str) -> bool:
    """Whether ``regex`` matches the (lower-cased) prompt somewhere just after a negation ("without pockets")."""
    return any(_NEGATION.search(prompt[:m.start()]) for m in re.finditer(regex, prompt))


def plain_match(prompt: str, regex: str) -> bool:
    """Whether ``regex`` matches the (lower-cased) prompt somewhere not just after a negation."""
    return _said(prompt, regex)


def asked(feature: Feature, spec: GarmentSpec) -> bool:
    """Whether the prompt names ``feature`` (its own words, or a lexicon word for its detail that the spec kept)."""
    prompt = spec.prompt.lower()
    if feature.detail is not None:
        return feature.detail in spec.details and _said(prompt, _detail_regex(feature.detail))
    return _said(prompt, feature.words or r"(?!)")


def unbuilt_notes(spec: GarmentSpec, design: GarmentDesign) -> tuple[str, ...]:
    """A note for every feature the prompt names that ``design`` does not sew (and no note of the design's says
    already); a more specific feature (kangaroo pocket, halter) stands for its detail (pockets, straps)."""
    notes: list[str] = []
    for feature in FEATURES:
        if not asked(feature, spec) or feature.built(design):
            continue
        said = (*design.notes, *notes)
        if any(note.startswith(prefix) for prefix in (feature.name, *feature.said_by) for note in said):
            continue
        notes.append(f"{feature.name}: {feature.instead(design)}")
    return tuple(notes)
