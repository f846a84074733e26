"""The reference body the garments are made for and fitted to (anny, MakeHuman CC0)."""

from __future__ import annotations

import importlib
from typing import Any

# Loaded on first use: the API validates body options with pipeline.body.shape and pipeline.body.bones at submit,
# and must not pay for scipy and trimesh (pipeline.body.model) to do it.
_EXPORTS = {
    "Body": "pipeline.body.model",
    "BodyMeasurements": "pipeline.body.measure",
    "BodyShape": "pipeline.body.shape",
    "load_body": "pipeline.body.model",
    "signed_distance_to_body": "pipeline.body.model",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name not in _EXPORTS:
        raise AttributeError(f"module 'pipeline.body' has no attribute {name!r}")
    return getattr(importlib.import_module(_EXPORTS[name]), name)
