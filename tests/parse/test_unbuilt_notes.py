"""A garment feature the prompt names and the sewing does not build is said in notes, with what was made instead
(the words an audit found dropped silently: halter or off-shoulder where it is not cut, cold-shoulder, kangaroo
pocket, ruffles, wrap dress, double-breasted, a pocket on a shirt, tie-front, a belt on trousers, a cropped jacket or
a jumpsuit); a feature that is sewn (double-breasted jackets, coats and vests, a pocket on a shirt's chest, a
kangaroo pocket on a hoodie or sweatshirt, a halter on tank tops and dresses, an off-shoulder neckline on pullover
tops and dresses and a belt on coats, jackets, cardigans and dresses, now are), or refused by the prompt ("not
off-shoulder", "without a belt"), makes no note."""

from __future__ import annotations

import json

import pytest

from pipeline.parse.parser import parse_prompt
from pipeline.parse.spec import DETAILS
from pipeline.parse.stage import run_parse
from pipeline.pattern.design import KIND_EXAMPLES, design_from_spec
from pipeline.pattern.unbuilt import FEATURES
from pipeline.stage import JobParams, StageContext

# prompt -> (the note's feature, words of what was made instead)
DROPPED = {
    "a white t-shirt with a halter neck": ("halter", "a t-shirt keeps its own shoulders"),
    "a black halter jumpsuit": ("halter", "jumpsuit is cut with a crew neckline and shoulder straps"),
    "a blue halter dress with long sleeves": ("halter", "dress is sewn sleeveless, without the long sleeves"),
    "an off-shoulder white shirt": ("off-shoulder", "a shirt keeps its own neckline and shoulders"),
    "a navy off-the-shoulder hoodie": ("off-shoulder", "a hoodie keeps its own neckline"),
    "a long off-shoulder wool coat": ("off-shoulder", "a coat keeps its own neckline"),
    "a black off-shoulder jumpsuit": ("off-shoulder", "jumpsuit is sewn with a crew neckline"),
    "a denim off-shoulder skirt": ("off-shoulder", "not cut: the a-line skirt is sewn from the waist down"),
    "an off-shoulder tank top": ("off-shoulder", "tank top is sewn with short sleeves"),
    "a white cold-shoulder t-shirt": ("cold-shoulder", "t-shirt is sewn with a crew neckline"),
    "a cropped hoodie with a kangaroo pocket": ("kangaroo pocket", "hoodie is sewn without it, with a closed pullover"),
    "a red dress with a pouch pocket": ("kangaroo pocket", "dress is sewn without it"),
    "a white blouse with ruffles": ("ruffles", "the blouse is plain"),
    "a frilly mini skirt": ("ruffles", "the a-line skirt is plain"),
    "a red wrap dress": ("wrap", "the dress's skirt is a wrap skirt, its bodice sewn closed"),
    "a double-breasted shirt": ("double-breasted", "shirt is sewn with a button placket with"),
    "a double-breasted cardigan": ("double-breasted", "cardigan is sewn with an open front"),
    "a white blouse with pockets": ("pockets", "blouse is sewn without pockets"),
    "a floral dress with pockets": ("pockets", "dress is sewn without pockets"),
    "a tie-front blouse": ("tie-front", "blouse is sewn without the tie, with a closed pullover front"),
    "a tie-front shirt": ("tie-front", "with a button placket with"),
    "blue jeans with a belt": ("belt", "the jeans are sewn without it (a belt is sewn round the waist of coats"),
    "a cropped jacket with a belt": ("belt", "the jacket is sewn without it"),
    "a black belted jumpsuit": ("belt", "the jumpsuit is sewn without it"),
    "jeans with cuffs": ("cuffs", "the jeans are sewn without cuffs"),
}


@pytest.mark.parametrize("prompt", sorted(DROPPED))
def test_a_feature_the_sewing_does_not_build_is_noted_with_what_was_made(prompt):
    feature, instead = DROPPED[prompt]
    notes = [n for n in design_from_spec(parse_prompt(prompt), 0).notes if n.startswith(f"{feature}: ")]
    assert len(notes) == 1 and instead in notes[0], design_from_spec(parse_prompt(prompt), 0).notes


def test_the_off_shoulder_words_are_read_not_ignored():
    """The parser leaves the off-shoulder words to the design (no spec field takes them): they are not reported as
    ignored where the design cuts the neckline; a word beside them still is."""
    for prompt in ("a white off-shoulder blouse", "a black off-the-shoulder dress", "a red bardot top",
                   "a grey off shoulders sweater"):
        spec = parse_prompt(prompt)
        assert not [n for n in spec.notes if n.startswith("ignored")], (prompt, spec.notes)
        assert design_from_spec(spec, 0).neckline == "off_shoulder", prompt
    assert "ignored: shimmery" in parse_prompt("a shimmery off-shoulder blouse").notes


@pytest.mark.parametrize("prompt, field, value", [
    ("a grey raglan sweatshirt", "sleeve_style", "raglan"), ("a white blouse with puff sleeves", "sleeve_style", "puff"),
    ("a blue dress with bell sleeves", "sleeve_style", "bell"), ("a red wrap skirt", "skirt", "wrap"),
])
def test_the_sleeve_styles_and_the_wrap_are_read_not_ignored(prompt, field, value):
    """Words the design sews (a raglan, puff or bell sleeve, a wrap skirt) are not reported as ignored."""
    spec = parse_prompt(prompt)
    assert not [n for n in spec.notes if n.startswith("ignored")], spec.notes
    assert getattr(design_from_spec(spec, 0), field) == value


def test_the_notes_reach_spec_json(tmp_path):
    run_parse(StageContext(tmp_path, JobParams(prompt="a cropped hoodie with a kangaroo pocket and ruffles"), "parse"))
    notes = json.loads((tmp_path / "spec.json").read_text(encoding="utf-8"))["notes"]
    assert [n.split(":")[0] for n in notes if n.split(":")[0] in ("kangaroo pocket", "pockets", "ruffles")] == [
        "kangaroo pocket", "ruffles"]  # the kangaroo pocket stands for its detail: no second pockets note


@pytest.mark.parametrize("prompt", [
    "olive cargo trousers", "a navy hoodie", "a white tiered maxi skirt with ruffles", "a navy wrap skirt",
    "a hoodie with no hood", "a shirt without pockets", "a hoodie without a kangaroo pocket", "a zip-up hoodie",
    "a red denim mini skirt with pleats", "a skirt with a drawstring waist", "a green sweatshirt",
    "a navy double-breasted coat", "a grey double-breasted blazer", "a black double-breasted vest",
    "a white shirt with a chest pocket", "a blue t-shirt with a pocket", "a grey hoodie with a kangaroo pocket",
    "a black sweatshirt with a pouch pocket", "a hoodie with pockets",
    "a black halter top", "a red halter-neck dress", "a white halter-neck sundress", "a green halterneck top",
    "a white off-shoulder blouse", "a black off-the-shoulder dress", "a grey off shoulder sweater",
    "a red bardot top", "a white blouse, not off-shoulder",
    "a belted trench coat", "a red dress with a sash", "a camel coat with a self-belt", "a coat without a belt",
    "a denim jacket with a belt", "a grey cardigan with a belt", "a blue shirt dress with a belt",
])
def test_a_feature_that_is_sewn_or_refused_makes_no_note(prompt):
    design = design_from_spec(parse_prompt(prompt), 0)
    assert not [n for n in design.notes if n.split(":")[0] in {f.name for f in FEATURES}], design.notes


def test_the_kinds_own_prompts_are_sewn_as_asked():
    for kind, prompt in KIND_EXAMPLES.items():
        assert design_from_spec(parse_prompt(prompt), 0).notes == (), kind


def test_double_breasted_is_cut_with_two_rows_of_buttons_where_it_is_sewn():
    for prompt in ("a navy double-breasted coat", "a grey double-breasted blazer", "a black double-breasted vest"):
        design = design_from_spec(parse_prompt(prompt), 0)
        assert design.closure == "double_breasted" and design.buttons in (4, 6) and not design.open_front, prompt


def test_a_pocket_is_sewn_on_a_shirt_s_chest_and_not_where_the_prompt_refuses_it():
    for prompt in ("a white shirt with a chest pocket", "a blue t-shirt with a pocket", "a navy polo with a pocket"):
        assert design_from_spec(parse_prompt(prompt), 0).pockets == "chest", prompt
    # "without pockets" was read as asking for them (the word matched, the parser's refusal unseen)
    for prompt in ("khaki trousers without pockets", "a shirt without pockets", "a jumpsuit with no pockets"):
        assert design_from_spec(parse_prompt(prompt), 0).pockets == "none", prompt
    assert design_from_spec(parse_prompt("a grey hoodie with a kangaroo pocket"), 0).pockets == "pouch"


@pytest.mark.parametrize("prompt, pockets", [
    ("a grey hoodie with a kangaroo pocket", "pouch"), ("a black sweatshirt with a pouch pocket", "pouch"),
    ("a hoodie with a muff pocket", "pouch"), ("a sweatshirt with pockets", "pouch"),
    # most hoodies have one: a plain hoodie (or a hooded sweatshirt) gets it unless the words refuse pockets
    ("a navy hoodie", "pouch"), ("a hooded sweatshirt", "pouch"), ("a navy hoodie without pockets", "none"),
    ("a hoodie without a kangaroo pocket", "none"), ("a navy hoodie without a pouch", "none"),
    ("a navy hoodie with no pocket", "none"), ("a green sweatshirt", "none"),
    # a zip splits it in two (pipeline.pattern.library.pockets.half_pouch); a cropped top is too short for it
    ("a grey zip-up hoodie", "pouch"), ("a grey zip-up hoodie with a kangaroo pocket", "pouch"),
    ("a grey zip-up hoodie without pockets", "none"), ("a cropped hoodie with a kangaroo pocket", "none"),
])
def test_a_pouch_pocket_is_sewn_on_hoodies_and_sweatshirts_that_ask_or_do_not_refuse(prompt, pockets):
    assert design_from_spec(parse_prompt(prompt), 0).pockets == pockets, prompt


def test_every_detail_of_the_spec_is_checked():
    # seams: every sewn garment has them
    assert {f.detail for f in FEATURES if f.detail} == set(DETAILS) - {"seams"}


@pytest.mark.parametrize("prompt, closure", [("a double-breasted waistcoat", "double_breasted"),
                                             ("a black waistcoat", "buttons"), ("a denim gilet", "buttons")])
def test_a_waistcoat_or_gilet_is_sewn_as_a_vest(prompt, closure):
    from pipeline.parse.parser import read_prompt
    from pipeline.pattern.design import design_from_spec

    reading = read_prompt(prompt)
    assert reading.category_source == "lexicon"  # the sentence model read the first as a skirt
    design = design_from_spec(reading.spec, 0)
    assert (design.kind, design.closure) == ("vest", closure)
