"""BodyShape: the anny phenotype a body is built from (each parameter in [0, 1], 0.5 = the average body)."""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, fields
from typing import Any

from pipeline.errors import InvalidInput


@dataclass(frozen=True)
class BodyShape:
    """anny's phenotype parameters. 0.5 everywhere is anny's neutral, average adult."""

    gender: float = 0.5
    """0 = female, 1 = male."""
    age: float = 0.5
    """0 = newborn, 1/3 ~ 25 years, 1 = 90 years in anny's anchors; 0.5 is a young adult."""
    muscle: float = 0.5
    weight: float = 0.5
    height: float = 0.5
    proportions: float = 0.5

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0.0 <= float(value) <= 1.0:
                raise InvalidInput(f"body.{f.name}: expected a number in [0, 1], got {value!r}", field=f"body.{f.name}")
            object.__setattr__(self, f.name, float(value))

    def to_dict(self) -> dict[str, float]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "BodyShape":
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise InvalidInput(
                f"body: unknown parameter(s) {', '.join(unknown)}; expected {', '.join(sorted(known))}", field="body"
            )
        return cls(**data)

    def cache_token(self) -> str:
        """Stable text identifying this shape in cache keys (rounded so float noise does not split the cache)."""
        return json.dumps({k: round(v, 6) for k, v in self.to_dict().items()}, sort_keys=True)
