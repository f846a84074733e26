"""Every example prompt of the development set reads as a person reads it (tests/parse/data/dev_prompts.tsv)."""

from __future__ import annotations

from pathlib import Path

import pytest

from pipeline.errors import UnsupportedGarment
from pipeline.parse.colors import delta_e_2000, lookup_color
from pipeline.parse.parser import parse_prompt
from pipeline.parse.spec import CATEGORIES, SLEEVE_LENGTHS

DATA = Path(__file__).parent / "data" / "dev_prompts.tsv"
MAX_DELTA_E = 10.0

# The TSV writes details as a person does; the spec's words for them.
DETAIL_WORDS = {"pocket": "pockets", "pockets": "pockets", "button": "buttons"}
SLEEVE_PHRASES = {"short sleeves": "short", "long sleeves": "long", "sleeveless": "none"}


def _rows() -> list[list[str]]:
    rows = []
    for line in DATA.read_text(encoding="utf-8").splitlines():
        if line.strip() and not line.startswith("#"):
            cells = line.split("\t")
            assert len(cells) == 6, line
            rows.append(cells)
    return rows


def _split_details(cell: str) -> tuple[set[str], str | None]:
    details: set[str] = set()
    sleeve = None
    if cell == "-":
        return details, sleeve
    for item in (part.strip() for part in cell.split(",")):
        if item in SLEEVE_PHRASES:
            sleeve = SLEEVE_PHRASES[item]
        else:
            details.add(DETAIL_WORDS.get(item, item))
    return details, sleeve


ROWS = _rows()


def test_the_development_set_is_all_there():
    assert len(ROWS) == 22
    assert sum(1 for r in ROWS if r[1] == "(refused)") == 2


@pytest.mark.parametrize("prompt,category,colour,material,pattern,details", ROWS, ids=[r[0] for r in ROWS])
def test_dev_prompt(prompt, category, colour, material, pattern, details):
    if category == "(refused)":
        with pytest.raises(UnsupportedGarment) as info:
            parse_prompt(prompt)
        assert info.value.field == "prompt"
        assert "supported categories: " + ", ".join(CATEGORIES) in info.value.message
        return
    spec = parse_prompt(prompt)
    assert spec.category == category
    assert spec.material == material
    assert spec.pattern == pattern
    want_details, want_sleeve = _split_details(details)
    assert set(spec.details) == want_details
    if want_sleeve is not None:
        assert spec.sleeve_length == want_sleeve
    assert spec.sleeve_length in SLEEVE_LENGTHS
    if colour == "-":
        assert spec.color_given is False
    else:
        assert spec.color_given is True
        named = lookup_color(colour.split())
        assert named is not None, colour
        got = spec.colors[0]
        assert got.name == colour or delta_e_2000(got.srgb, named) <= MAX_DELTA_E, (got, colour)
