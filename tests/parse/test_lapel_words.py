"""Which prompts get lapels: a tailored jacket, blazer or coat has them (notched, or peak when asked) unless its
words ask for another neckline or refuse a collar; cardigans and vests when the words say lapels; a shawl collar is
sewn as notched lapels, said in notes; lapels asked of a garment that cannot take them are noted. The design record
carries the choice and refuses a style it does not know, naming the field."""

from __future__ import annotations

import json

import pytest

from pipeline.errors import InvalidInput
from pipeline.parse.parser import parse_prompt
from pipeline.pattern.design import LAPEL_STYLES, GarmentDesign, design_from_spec


def _design(prompt: str, seed: int = 0) -> GarmentDesign:
    return design_from_spec(parse_prompt(prompt), seed)


@pytest.mark.parametrize("prompt, kind, closure, lapels", [
    ("a black blazer", "jacket", "none", "notched"),
    ("a black blazer with notched lapels", "jacket", "none", "notched"),
    ("a grey buttoned blazer with peak lapels", "jacket", "buttons", "peak"),
    ("a navy double-breasted wool coat", "coat", "double_breasted", "notched"),
    ("a tan trench coat", "coat", "none", "notched"),
    ("a long wool coat", "coat", "none", "notched"),
    ("a navy wool jacket", "jacket", "none", "notched"),
    ("a trucker jacket with lapels", "jacket", "buttons", "notched"),  # the words win over the make
    ("a black vest with lapels", "vest", "buttons", "notched"),
])
def test_tailored_garments_get_lapels(prompt, kind, closure, lapels):
    design = _design(prompt)
    assert (design.kind, design.closure, design.lapels) == (kind, closure, lapels), design
    assert design.collar == "none", "the lapels bring their own fall collar"
    assert not any(n.split(":")[0] in ("lapels", "peak lapels", "collar") for n in design.notes), design.notes


@pytest.mark.parametrize("prompt, collar", [
    ("a mandarin collar jacket", "mandarin"),
    ("a jacket with a stand collar", "mandarin"),
    ("a black zip jacket", "none"),
    ("a collarless jacket", "none"),
    ("a jacket without lapels", "none"),
    ("a navy bomber jacket", "none"),
    ("a hooded jacket", "none"),
    ("a beige knit cardigan", "none"),
    ("a black buttoned vest", "none"),
    ("a white cotton t-shirt", "none"),
])
def test_other_necklines_keep_today_s_make(prompt, collar):
    design = _design(prompt)
    assert design.lapels == "none" and design.collar == collar, design


@pytest.mark.parametrize("prompt", ["a denim jacket", "a light blue jean jacket", "a western jacket"])
def test_a_denim_jacket_is_a_trucker_with_a_shirt_collar_on_a_buttoned_front(prompt):
    design = _design(prompt)
    assert (design.kind, design.closure, design.collar, design.lapels) == ("jacket", "buttons", "shirt", "none")
    assert 4 <= design.buttons <= 6


def test_a_zipped_denim_jacket_keeps_its_zip_and_no_collar():
    design = _design("a blue denim jacket with a zip")
    assert (design.closure, design.collar, design.lapels) == ("zip", "none", "none")


def test_a_shawl_collar_is_sewn_as_notched_lapels_and_said_in_notes():
    design = _design("a grey wool jacket with a shawl collar")
    assert design.lapels == "notched"
    notes = [n for n in design.notes if n.startswith("shawl collar: ")]
    assert len(notes) == 1 and "notched lapels" in notes[0] and "not built" in notes[0], design.notes
    cardigan = _design("a cream shawl collar cardigan")
    assert cardigan.kind == "cardigan" and cardigan.lapels == "notched"


@pytest.mark.parametrize("prompt, feature, instead", [
    ("a white t-shirt with lapels", "lapels", "without lapels"),
    ("a grey shirt with peak lapels", "peak lapels", "shirt collar, without lapels"),
    ("a black zip jacket with lapels", "lapels", "zip front, without lapels"),
    ("a mandarin collar jacket with lapels", "lapels", "mandarin collar, without lapels"),
])
def test_lapels_asked_where_they_are_not_cut_are_noted_once(prompt, feature, instead):
    design = _design(prompt)
    assert design.lapels == "none"
    notes = [n for n in design.notes if n.split(":")[0] in ("lapels", "peak lapels")]
    assert len(notes) == 1 and notes[0].startswith(f"{feature}: ") and instead in notes[0], design.notes


def test_the_seed_varies_the_lapels_within_the_words():
    """Same words, other seeds: the same lapel style (the cut's break point and widths vary, tests/sewing)."""
    assert {_design("a black blazer with peak lapels", seed).lapels for seed in range(5)} == {"peak"}


def test_the_design_record_carries_the_lapels():
    design = _design("a grey buttoned blazer with peak lapels", 3)
    data = json.loads(json.dumps(design.to_dict()))
    assert data["lapels"] == "peak"
    assert GarmentDesign.from_dict(data) == design
    with pytest.raises(InvalidInput) as info:
        GarmentDesign.from_dict(dict(data, lapels="shawl"), where="spec.design")
    assert info.value.field == "spec.design.lapels"
    with pytest.raises(InvalidInput) as info:
        GarmentDesign.from_dict({k: v for k, v in data.items() if k != "lapels"}, where="spec.design")
    assert info.value.field == "spec.design.lapels"


def test_the_lapel_vocabulary_is_the_library_s():
    from pipeline.pattern.library.lapels import LAPEL_STYLES as LIBRARY

    assert set(LAPEL_STYLES) == {"none", *LIBRARY}
