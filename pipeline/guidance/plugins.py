"""A small registry of plug-ins chosen by name, with typed options that fail loudly.

Guidance (embedded / diffusion) and normal estimators are picked this way. Built-in plug-ins are named by a
``module:attribute`` entry so that choosing ``embedded`` never imports diffusers; a plug-in registered at run time
is given as the object itself. A duplicate name raises; an unknown name or option key is refused with an
``InvalidInput`` naming the option.
"""

from __future__ import annotations

import dataclasses
import importlib
import types
import typing
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Generic, TypeVar

from pipeline.errors import InvalidInput

T = TypeVar("T")


@dataclass(frozen=True)
class Plugin(Generic[T]):
    """One named implementation: ``options_cls`` is a frozen dataclass, ``factory(options, **context)`` builds it."""

    name: str
    options_cls: type
    factory: Callable[..., T]
    summary: str = ""
    option_prefixes: tuple[str, ...] = ()
    """Further job option prefixes the plug-in reads besides its kind's (``capture`` for ``capture.up=...``);
    ``options_for`` merges them under the kind's own."""


class PluginRegistry(Generic[T]):
    """Plug-ins of one kind (``kind`` names the job option that selects them, e.g. ``guidance``)."""

    def __init__(self, kind: str, builtins: Mapping[str, str]) -> None:
        self.kind = kind
        self._entries: dict[str, str | Plugin[T]] = dict(builtins)

    def names(self) -> tuple[str, ...]:
        return tuple(sorted(self._entries))

    def register(self, plugin: Plugin[T]) -> None:
        """Add a plug-in; a name already taken (built-in or not) raises ``ValueError``."""
        if plugin.name in self._entries:
            raise ValueError(f"{self.kind} plug-in {plugin.name!r} is already registered")
        self._entries[plugin.name] = plugin

    def get(self, name: str) -> Plugin[T]:
        """The plug-in called ``name``; an unknown name is refused with the list of known ones."""
        entry = self._entries.get(name)
        if entry is None:
            raise InvalidInput(
                f"{self.kind}: unknown {self.kind} {name!r}; expected one of {', '.join(self.names())}",
                field=self.kind,
            )
        if isinstance(entry, str):
            module_name, _, attr = entry.partition(":")
            entry = getattr(importlib.import_module(module_name), attr)
            self._entries[name] = entry
        return entry

    def parse_options(self, name: str, raw: Mapping[str, Any]) -> Any:
        """Build ``name``'s options dataclass from ``raw`` (values may be strings, as the command line gives them)."""
        plugin = self.get(name)
        return build_options(plugin.options_cls, raw, f"{self.kind}.")

    def create(self, name: str, raw_options: Mapping[str, Any], **context: Any) -> T:
        """Instantiate plug-in ``name`` with its parsed options and the caller's context (scene, preset ...)."""
        options = self.parse_options(name, raw_options)
        return self.get(name).factory(options, **context)


def options_for(registry: "PluginRegistry[Any]", name: str, job_options: Mapping[str, Any]) -> dict[str, Any]:
    """Plug-in ``name``'s raw options from flat job options: its kind's ``kind.key`` ones and, for a plug-in with
    ``option_prefixes``, the ``prefix.key`` ones (a key given both ways takes the kind's)."""
    picked: dict[str, Any] = {}
    for prefix in registry.get(name).option_prefixes:
        picked.update(options_under(job_options, prefix)[1])
    picked.update(options_under(job_options, registry.kind)[1])
    return picked


def options_under(job_options: Mapping[str, Any], kind: str) -> tuple[str | None, dict[str, Any]]:
    """Split flat job options into the chosen plug-in name (``kind=...``) and its ``kind.key=value`` options."""
    prefix = f"{kind}."
    chosen = job_options.get(kind)
    picked = {key[len(prefix):]: value for key, value in job_options.items() if key.startswith(prefix)}
    return (None if chosen is None else str(chosen)), picked


def build_options(options_cls: type, raw: Mapping[str, Any], field_prefix: str = "") -> Any:
    """Instantiate a frozen options dataclass, coercing strings to each field's type; unknown keys are refused."""
    fields = {f.name: f for f in dataclasses.fields(options_cls)}
    unknown = sorted(set(raw) - set(fields))
    if unknown:
        known = ", ".join(sorted(fields)) or "(none)"
        raise InvalidInput(
            f"{field_prefix}{unknown[0]}: unknown option; expected one of {known}", field=f"{field_prefix}{unknown[0]}"
        )
    hints = typing.get_type_hints(options_cls)
    values = {key: _coerce(value, hints[key], f"{field_prefix}{key}") for key, value in raw.items()}
    return options_cls(**values)


def _coerce(value: Any, hint: Any, field_name: str) -> Any:
    allowed = _strip_optional(hint)
    if value is None and allowed is not hint:
        return None
    try:
        if allowed is bool:
            return _to_bool(value)
        if allowed in (int, float, str):
            if allowed is int and isinstance(value, float) and not value.is_integer():
                raise ValueError(value)
            if isinstance(value, bool) and allowed is not str:
                raise ValueError(value)
            return allowed(value)
    except (TypeError, ValueError):
        raise InvalidInput(
            f"{field_name}: expected {allowed.__name__}, got {value!r}", field=field_name
        ) from None
    return value


def _strip_optional(hint: Any) -> Any:
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        if len(args) == 1:
            return args[0]
    return hint


def _to_bool(value: Any) -> bool:
    if isinstance(value, bool):
        return value
    text = str(value).strip().lower()
    if text in ("1", "true", "yes", "on"):
        return True
    if text in ("0", "false", "no", "off"):
        return False
    raise ValueError(value)
