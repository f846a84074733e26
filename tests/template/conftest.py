import pytest
from template_cases import CASES, make_spec

from pipeline.body import load_body
from pipeline.presets import get_preset
from pipeline.template.build import build_template


@pytest.fixture(scope="session")
def body():
    return load_body()


@pytest.fixture(scope="session")
def template_of(body):
    """Build (and remember) the draft template for (case name, seed); cases are named in CASES."""
    cache = {}
    config = get_preset("draft").template

    def get(case: str, seed: int = 0):
        key = (case, seed)
        if key not in cache:
            category, fields = CASES[case]
            cache[key] = build_template(make_spec(category, **fields), seed, config, body)
        return cache[key]

    return get
