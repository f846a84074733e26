"""The plug-in registry: names, duplicates, options parsed from strings, loud refusals."""

from __future__ import annotations

from dataclasses import dataclass

import pytest

from pipeline.errors import InvalidInput
from pipeline.guidance.plugins import Plugin, PluginRegistry, build_options, options_under
from pipeline.guidance.registry import GUIDANCE


@dataclass(frozen=True)
class _Opts:
    steps: int = 3
    scale: float = 1.0
    name: str | None = None
    flag: bool = False


def _registry() -> PluginRegistry:
    reg: PluginRegistry = PluginRegistry("guidance", {})
    reg.register(Plugin("echo", _Opts, lambda options, **ctx: (options, ctx)))
    return reg


def test_builtin_guidance_names_are_listed():
    assert {"embedded", "diffusion"} <= set(GUIDANCE.names())


def test_duplicate_name_raises_including_builtins():
    reg = _registry()
    with pytest.raises(ValueError, match="already registered"):
        reg.register(Plugin("echo", _Opts, lambda o, **c: None))
    with pytest.raises(ValueError, match="already registered"):
        GUIDANCE.register(Plugin("embedded", _Opts, lambda o, **c: None))


def test_unknown_name_is_refused_with_the_known_names():
    with pytest.raises(InvalidInput) as err:
        GUIDANCE.get("dall-e")
    assert err.value.field == "guidance"
    assert "embedded" in err.value.message and "diffusion" in err.value.message


def test_options_are_coerced_from_command_line_strings():
    options, ctx = _registry().create("echo", {"steps": "7", "scale": "2.5", "flag": "yes"}, scene="s")
    assert options == _Opts(steps=7, scale=2.5, name=None, flag=True)
    assert ctx == {"scene": "s"}


def test_unknown_option_key_fails_loudly_naming_it():
    with pytest.raises(InvalidInput) as err:
        build_options(_Opts, {"stpes": "7"}, "guidance.")
    assert err.value.field == "guidance.stpes"
    assert "steps" in err.value.message


@pytest.mark.parametrize("key,value", [("steps", "seven"), ("steps", "2.5"), ("scale", "x"), ("flag", "maybe")])
def test_badly_typed_option_names_field_and_type(key, value):
    with pytest.raises(InvalidInput) as err:
        build_options(_Opts, {key: value}, "guidance.")
    assert err.value.field == f"guidance.{key}"


def test_job_options_split_by_prefix():
    name, picked = options_under({"guidance": "diffusion", "guidance.model_dir": "/m", "normals": "x"}, "guidance")
    assert name == "diffusion"
    assert picked == {"model_dir": "/m"}
    assert options_under({}, "guidance") == (None, {})
