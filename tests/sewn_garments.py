"""Sewn garments for tests outside tests/sewing that need a real template: sewn by the template stage's own
route through its cache (``pipeline.template.sew_cache``; tests/conftest.py gives each test run its own), so each
prompt, seed and budget is sewn once a run, whichever of the test processes or job workers asks first."""

from __future__ import annotations

from functools import lru_cache

from pipeline.presets import TemplateConfig


@lru_cache(maxsize=None)
def sewn_garment(prompt: str, seed: int = 0, vertex_budget: int = 3000):
    """The SewnTemplate the template stage makes for ``prompt`` on the reference body."""
    from pipeline.template.sewn import sew_prompt

    return sew_prompt(prompt, seed, TemplateConfig(vertex_budget=vertex_budget))
