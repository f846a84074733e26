"""Bad prompts are refused with an error naming the field; unknown garments go to the sentence model."""

from __future__ import annotations

import pytest

from pipeline.errors import InvalidInput, UnsupportedGarment
from pipeline.parse.parser import parse_prompt, read_prompt
from pipeline.parse.semantic import nearest_category
from pipeline.parse.spec import CATEGORIES
from pipeline.parse.text import MAX_PROMPT_CHARS, words


@pytest.mark.parametrize("prompt", [None, 42, b"a red t-shirt", ["a dress"]])
def test_non_text_is_refused(prompt):
    with pytest.raises(InvalidInput) as info:
        parse_prompt(prompt)  # type: ignore[arg-type]
    assert info.value.field == "prompt"
    assert "expected text" in info.value.message


@pytest.mark.parametrize("prompt", ["", "   ", "\n\t"])
def test_empty_is_refused(prompt):
    with pytest.raises(InvalidInput) as info:
        parse_prompt(prompt)
    assert info.value.field == "prompt" and "empty" in info.value.message


def test_length_cap():
    at_cap = ("a red t-shirt " * 100)[:MAX_PROMPT_CHARS]
    assert parse_prompt(at_cap).category == "t-shirt"
    with pytest.raises(InvalidInput) as info:
        parse_prompt(at_cap + "x")
    assert info.value.field == "prompt"
    assert f"at most {MAX_PROMPT_CHARS} characters, got {MAX_PROMPT_CHARS + 1}" in info.value.message


@pytest.mark.parametrize(
    "prompt",
    ["a car", "a baseball cap", "a hat", "a pair of shoes", "a toaster", "a leather handbag", "red", "🚗🚗",
     "a big friendly dog", "black leather dress shoes", "a top hat", "a tote bag with a t-shirt print"],
)
def test_things_we_do_not_make_are_refused_with_the_categories(prompt):
    with pytest.raises(UnsupportedGarment) as info:
        parse_prompt(prompt)
    assert info.value.field == "prompt"
    assert info.value.code == "unsupported_garment"
    assert info.value.message.endswith("supported categories: " + ", ".join(CATEGORIES))


@pytest.mark.parametrize("phrase", ["car", "baseball cap", "hat", "pair of shoes", "sunglasses", "laptop"])
def test_the_sentence_model_itself_refuses_non_garments(phrase):
    # Straight to the fallback, past the lexicon's own list of hats and shoes.
    assert nearest_category(phrase) is None


@pytest.mark.parametrize(
    "prompt,category",
    [
        ("a henley", "t-shirt"),
        ("a black bomber jacket", "long-sleeve shirt"),
        ("a beige trench coat", "long-sleeve shirt"),
        ("a blue leotard", "jumpsuit"),
        ("a silk kimono", "dress"),
        ("red swim trunks", "shorts"),
        ("a jean jacket", "long-sleeve shirt"),
    ],
)
def test_garment_words_outside_the_lexicon_find_their_category(prompt, category):
    reading = read_prompt(prompt)
    assert reading.category_source == "sentence model"
    assert reading.spec.category == category
    assert reading.similarity is not None and reading.similarity >= 0.5
    assert any("similarity" in note for note in reading.spec.notes)


def test_a_garment_with_an_accessory_after_with_is_still_made():
    assert parse_prompt("a polo shirt with a matching cap").category == "t-shirt"
    assert parse_prompt("a t-shirt and a hat").category == "t-shirt"


def test_a_modifier_word_is_not_taken_for_the_garment():
    # "jean" qualifies the jacket (denim); it must not make trousers of it.
    spec = parse_prompt("a jean jacket")
    assert spec.category == "long-sleeve shirt" and spec.material == "denim"


def test_unicode_accents_and_emoji_do_not_crash():
    spec = parse_prompt("Une jolie robe... no: a crème-coloured T‑SHIRT 👕✨ for café evenings")
    assert spec.category == "t-shirt"
    # Full-width letters fold under NFKC.
    assert parse_prompt("ａ ｒｅｄ ｔ-ｓｈｉｒｔ").colors[0].name == "red"
    assert words("Crème T-Shirt 👕, 3/4 sleeves") == ["creme", "t", "shirt", "3", "4", "sleeves"]
    assert parse_prompt("STRASSE dress ß").category == "dress"


def test_only_the_garment_words_reach_the_sentence_model():
    # Colours, cloths, patterns and filler words are read by the lexicon and kept out of the embedded phrase.
    reading = read_prompt("a crimson-coloured silk kimono with floral print")
    assert reading.spec.category == "dress"
    assert (reading.spec.material, reading.spec.pattern, reading.spec.colors[0].name) == ("silk", "floral", "crimson")
    assert any("read 'kimono' as a dress" in note for note in reading.spec.notes)
