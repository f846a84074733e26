"""Paraphrases, synonyms, lengths, sleeves and fits read as a person reads them."""

from __future__ import annotations

import pytest

from pipeline.parse.colors import delta_e_2000, lookup_color
from pipeline.parse.parser import parse_prompt, read_prompt

# prompt -> the fields it must set (others are free). "colour" is a colour-table name the primary colour must
# match (same name, or CIEDE2000 <= 10).
CASES: list[tuple[str, dict[str, object]]] = [
    ("a white tee", {"category": "t-shirt", "colour": "white", "sleeve_length": "short"}),
    ("crimson polo", {"category": "t-shirt", "colour": "crimson", "details": {"collar"}}),
    ("navy blue slacks", {"category": "trousers", "colour": "navy", "material": "wool"}),
    ("khaki chinos", {"category": "trousers", "colour": "khaki", "material": "cotton"}),
    ("chinos", {"category": "trousers", "colour": "khaki", "color_given": False}),
    ("jeans", {"category": "trousers", "material": "denim", "colour": "denim blue", "color_given": False}),
    ("skinny black jeans", {"category": "trousers", "colour": "black", "fit": "tight", "material": "denim"}),
    ("a red frock", {"category": "dress", "colour": "red"}),
    ("a floor-length gown", {"category": "dress", "length": "floor", "material": "satin"}),
    ("a yellow sundress", {"category": "dress", "sleeve_length": "none", "details": {"straps"}}),
    ("a knee-length skirt", {"category": "skirt", "length": "knee"}),
    ("a midi skirt in burgundy velvet", {"category": "skirt", "length": "midi", "colour": "burgundy",
                                         "material": "velvet"}),
    ("a red mini skirt", {"category": "skirt", "length": "mini"}),
    ("a long skirt", {"category": "skirt", "length": "ankle"}),
    ("a short skirt", {"category": "skirt", "length": "above_knee"}),
    ("a maxi dress", {"category": "dress", "length": "ankle"}),
    ("linen culottes", {"category": "trousers", "length": "midi", "fit": "loose", "material": "linen"}),
    ("denim overalls", {"category": "jumpsuit", "material": "denim", "details": {"straps"}, "sleeve_length": "none"}),
    ("a khaki boiler suit", {"category": "jumpsuit", "sleeve_length": "long", "colour": "khaki"}),
    ("a grey hoodie", {"category": "hoodie", "details": {"hood"}, "sleeve_length": "long"}),
    ("a hooded sweatshirt", {"category": "hoodie", "details": {"hood"}}),
    ("a sweatshirt with a hood", {"category": "hoodie"}),
    ("a sleeveless blouse", {"category": "tank top", "sleeve_length": "none", "material": "silk"}),
    ("a short-sleeved shirt", {"category": "t-shirt", "sleeve_length": "short"}),
    ("a shirt with long sleeves", {"category": "long-sleeve shirt", "sleeve_length": "long"}),
    ("a top with 3/4 sleeves", {"category": "long-sleeve shirt", "sleeve_length": "three_quarter"}),
    ("a dress with cap sleeves", {"category": "dress", "sleeve_length": "cap"}),
    ("a sleeveless dress", {"category": "dress", "sleeve_length": "none"}),
    ("a loose linen shirt", {"category": "long-sleeve shirt", "fit": "loose", "material": "linen"}),
    ("an oversized t-shirt", {"category": "t-shirt", "fit": "loose"}),
    ("a fitted black dress", {"category": "dress", "fit": "tight", "colour": "black"}),
    ("a tartan kilt", {"category": "skirt", "pattern": "plaid", "material": "wool", "details": {"pleats"}}),
    ("a plaid flannel shirt", {"category": "long-sleeve shirt", "pattern": "plaid", "material": "wool"}),
    ("gingham shorts", {"category": "shorts", "pattern": "checks"}),
    ("a camo t-shirt", {"category": "t-shirt", "pattern": "camouflage"}),
    ("a pinstriped suit trousers", {"category": "trousers", "pattern": "stripes"}),
    ("a ruffled chiffon blouse", {"category": "t-shirt", "material": "chiffon", "details": {"ruffles"}}),
    ("a teal tank", {"category": "tank top", "colour": "teal"}),
    ("an ivory satin slip dress", {"category": "dress", "colour": "ivory", "material": "satin"}),
    ("a charcoal wool skirt with pleats and a belt", {"category": "skirt", "colour": "charcoal",
                                                     "details": {"pleats", "belt"}}),
    ("a coral romper", {"category": "jumpsuit", "colour": "coral", "length": "above_knee"}),
    ("a lavender cardigan", {"category": "long-sleeve shirt", "colour": "lavender", "material": "knit"}),
    ("mint green shorts", {"category": "shorts", "colour": "mint green"}),
    ("a cream knit sweater", {"category": "long-sleeve shirt", "colour": "cream"}),
    ("a camel corduroy skirt", {"category": "skirt", "colour": "camel", "material": "corduroy"}),
    ("an olive green jumpsuit", {"category": "jumpsuit", "colour": "olive green"}),
    ("cropped jeans", {"category": "trousers", "length": "midi"}),
    ("a cropped hoodie", {"category": "hoodie", "length": "cropped"}),
    ("bermuda shorts", {"category": "shorts", "length": "knee"}),
    ("sweatpants", {"category": "trousers", "material": "fleece"}),
    ("leggings", {"category": "trousers", "fit": "tight"}),
    ("a leather miniskirt", {"category": "skirt", "length": "mini", "material": "leather"}),
    ("a t-shirt dress", {"category": "dress"}),
    ("a dress shirt", {"category": "long-sleeve shirt", "details": {"buttons", "collar"}}),
    ("a zip-up hoodie", {"category": "hoodie", "details": {"hood", "zipper"}}),
    ("Women's BLACK T-Shirt!!!", {"category": "t-shirt", "colour": "black"}),
    ("a red and white striped t-shirt", {"category": "t-shirt", "colour": "red", "pattern": "stripes"}),
    ("a polka dot dress", {"category": "dress", "pattern": "polka dots", "color_given": False}),
    ("cargo shorts", {"category": "shorts", "details": {"pockets"}}),
    ("a pleated tennis skirt", {"category": "skirt", "length": "mini", "details": {"pleats"}}),
    ("an off-white linen button-down shirt", {"category": "long-sleeve shirt", "colour": "offwhite",
                                              "details": {"buttons", "collar"}, "material": "linen"}),
    ("dark navy chinos", {"category": "trousers", "color_given": True}),
]


@pytest.mark.parametrize("prompt,want", CASES, ids=[c[0] for c in CASES])
def test_paraphrase(prompt, want):
    spec = parse_prompt(prompt)
    for field_name, expected in want.items():
        if field_name == "colour":
            named = lookup_color(str(expected).split())
            assert named is not None, expected
            got = spec.colors[0]
            assert got.name == expected or delta_e_2000(got.srgb, named) <= 10.0, (got, expected)
        elif field_name == "details":
            assert set(spec.details) == expected
        else:
            assert getattr(spec, field_name) == expected, (field_name, spec)


def test_cases_are_many_and_read_by_the_lexicon():
    assert len(CASES) >= 30
    # None of these needs the sentence model: the lexicon alone reads them.
    assert {read_prompt(p).category_source for p, _ in CASES} == {"lexicon"}


def test_two_named_colours_keep_prompt_order():
    spec = parse_prompt("a red and white striped t-shirt")
    assert [c.name for c in spec.colors] == ["red", "white"]


def test_one_colour_with_a_pattern_gets_a_contrasting_second():
    spec = parse_prompt("a navy striped shirt")
    assert spec.colors[0].name == "navy"
    assert len(spec.colors) == 2
    assert delta_e_2000(spec.colors[0].srgb, spec.colors[1].srgb) > 30


def test_defaults_follow_the_garment():
    jeans = parse_prompt("jeans")
    assert (jeans.material, jeans.length, jeans.sleeve_length) == ("denim", "ankle", "none")
    gown = parse_prompt("a gown")
    assert gown.length == "floor"
    tartan = parse_prompt("a tartan skirt")
    assert tartan.material == "wool"
    silk_tartan = parse_prompt("a silk tartan skirt")
    assert silk_tartan.material == "silk"  # the prompt's own word beats the pattern's cloth


def test_no_colour_gets_a_default_and_says_so():
    spec = parse_prompt("a linen dress")
    assert spec.color_given is False
    assert spec.colors[0].name == "beige"
    assert any("no colour named" in note for note in spec.notes)


def test_sleeves_on_a_bottom_are_ignored_with_a_note():
    spec = parse_prompt("a skirt with long sleeves")
    assert spec.category == "skirt" and spec.sleeve_length == "none"
    assert any("sleeves" in note for note in spec.notes)


def test_unknown_words_are_reported_not_dropped_silently():
    spec = parse_prompt("ripped light-wash jeans")
    assert any("ripped" in note for note in spec.notes)


def test_a_garment_named_after_with_is_a_part_not_the_garment():
    assert parse_prompt("a dress with a shirt collar").category == "dress"
    assert parse_prompt("a blue skirt and a white top").category == "skirt"


@pytest.mark.parametrize(
    "prompt,absent",
    [
        ("a dress without pockets", "pockets"),
        ("a hoodie with no hood", "hood"),
        ("a skirt with pockets but no pleats", "pleats"),
    ],
)
def test_negated_details_are_left_out(prompt, absent):
    spec = parse_prompt(prompt)
    assert absent not in spec.details
    assert any("left out as asked" in note for note in spec.notes)
    assert not any(note.startswith("ignored") for note in spec.notes)


def test_negated_pattern_and_material_fall_back_to_defaults():
    assert parse_prompt("a plain dress, not floral").pattern == "solid"
    assert parse_prompt("a non-denim skirt").material == "cotton"
    assert parse_prompt("a skirt with pockets but no pleats").details == ("pockets",)


def test_a_modifier_on_a_colour_with_no_css_name_moves_it_in_lab():
    from pipeline.parse.colors import srgb_to_lab

    dark_navy = parse_prompt("dark navy chinos").colors[0]
    assert dark_navy.name == "dark navy"
    assert srgb_to_lab(dark_navy.srgb)[0] < srgb_to_lab(lookup_color(["navy"]))[0] - 5
