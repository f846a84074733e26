"""The colour table and modifiers: values against known swatches, modifiers measured in CIELAB."""

from __future__ import annotations

import pytest

from pipeline.parse.colors import (
    MODIFIERS,
    apply_modifier,
    color_table,
    delta_e_2000,
    lookup_color,
    srgb_to_lab,
    srgb_to_linear,
)
from pipeline.parse.lexicon import DEFAULT_COLOR_BY_MATERIAL, GARMENT_WORDS, PATTERN_PALETTE
from pipeline.parse.parser import parse_prompt


def test_css_and_fashion_names_resolve_to_their_swatches():
    assert lookup_color(["crimson"]) == pytest.approx((220 / 255, 20 / 255, 60 / 255))
    assert lookup_color(["navy", "blue"]) == pytest.approx((0.0, 0.0, 128 / 255))
    assert lookup_color(["dark", "olive", "green"]) == pytest.approx((85 / 255, 107 / 255, 47 / 255))
    for name in ("burgundy", "maroon", "navy", "teal", "olive", "mustard", "khaki", "beige", "camel", "charcoal",
                 "ivory", "cream", "coral", "lavender", "mint"):
        assert name in color_table(), name
    # Shop khaki is a greyish tan, not CSS's pale yellow (240, 230, 140).
    assert delta_e_2000(lookup_color(["khaki"]), (240 / 255, 230 / 255, 140 / 255)) > 10


def test_every_default_colour_the_lexicon_names_exists():
    names = set(DEFAULT_COLOR_BY_MATERIAL.values())
    names |= {w.color for w in GARMENT_WORDS.values() if w.color}
    names |= {n for palette in PATTERN_PALETTE.values() for n in palette}
    for name in names:
        assert lookup_color(name.split()) is not None, name


@pytest.mark.parametrize("base", ["red", "blue", "green", "purple", "pink", "brown", "grey"])
def test_light_and_dark_move_lightness_the_right_way(base):
    srgb = lookup_color([base])
    lightness = srgb_to_lab(srgb)[0]
    assert srgb_to_lab(apply_modifier(srgb, "light"))[0] > lightness + 10
    assert srgb_to_lab(apply_modifier(srgb, "pale"))[0] > lightness + 10
    assert srgb_to_lab(apply_modifier(srgb, "dark"))[0] < lightness - 10
    assert srgb_to_lab(apply_modifier(srgb, "deep"))[0] < lightness - 5


def test_pale_and_muted_lower_chroma():
    srgb = lookup_color(["red"])
    _, a, b = srgb_to_lab(srgb)
    for modifier in ("pale", "muted", "pastel"):
        _, a2, b2 = srgb_to_lab(apply_modifier(srgb, modifier))
        assert (a2**2 + b2**2) ** 0.5 < 0.8 * (a**2 + b**2) ** 0.5, modifier


def test_modified_colours_stay_displayable():
    for name, srgb in list(color_table().items())[::7]:
        for modifier in MODIFIERS:
            assert all(0.0 <= c <= 1.0 for c in apply_modifier(srgb, modifier)), (name, modifier)


def test_prompt_modifiers_prefer_a_css_name_when_there_is_one():
    # CSS has lightblue; "light blue" must be exactly that swatch, not blue pushed in Lab.
    spec = parse_prompt("a light blue shirt")
    assert spec.colors[0].name == "light blue"
    assert spec.colors[0].srgb == pytest.approx((173 / 255, 216 / 255, 230 / 255))
    # No CSS "pale lilac": lilac made paler.
    pale = parse_prompt("a pale lilac dress").colors[0]
    assert pale.name == "pale lilac"
    assert srgb_to_lab(pale.srgb)[0] > srgb_to_lab(lookup_color(["lilac"]))[0] + 10


def test_light_wash_reads_as_light_blue():
    colour = parse_prompt("light-wash jeans").colors[0]
    assert colour.name == "light blue"
    assert delta_e_2000(colour.srgb, lookup_color(["lightblue"])) <= 10


def test_delta_e_2000_against_published_pair():
    # Sharma, Wu & Dalal (2005) test data, pair 1: Lab (50, 2.6772, -79.7751) vs (50, 0, -82.7485) -> 2.0425.
    from skimage.color import deltaE_ciede2000

    assert float(deltaE_ciede2000([50, 2.6772, -79.7751], [50, 0, -82.7485])) == pytest.approx(2.0425, abs=1e-4)
    assert delta_e_2000((1, 0, 0), (1, 0, 0)) == pytest.approx(0.0, abs=1e-9)


def test_srgb_to_linear_matches_the_transfer_curve():
    assert srgb_to_linear((0.0, 1.0, 0.5)) == pytest.approx((0.0, 1.0, 0.21404), abs=1e-5)
    assert srgb_to_linear((0.04045, 0.02, 0.9))[1] == pytest.approx(0.02 / 12.92)


def test_out_of_gamut_results_keep_their_lightness():
    # Pure blue made deep: the Lab target is out of the sRGB gamut; chroma gives way, lightness does not.
    blue = lookup_color(["blue"])
    deep = apply_modifier(blue, "deep")
    assert srgb_to_lab(deep)[0] == pytest.approx(srgb_to_lab(blue)[0] + MODIFIERS["deep"][0], abs=0.5)
