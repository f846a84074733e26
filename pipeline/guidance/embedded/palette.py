"""Colours: the palette a pattern draws from (the spec's colours, else derived contrasts)."""

from __future__ import annotations

import numpy as np

from pipeline.parse.colors import srgb_array_to_linear as srgb_to_linear
from pipeline.parse.spec import GarmentSpec


def _luminance(srgb: np.ndarray) -> float:
    return float(srgb_to_linear(srgb) @ np.array([0.2126, 0.7152, 0.0722]))


def contrast_color(srgb: np.ndarray) -> np.ndarray:
    """A colour that reads against ``srgb``: off-white on dark colours, a deep shade of it on light ones."""
    if _luminance(srgb) < 0.25:
        return np.array([0.93, 0.91, 0.86])
    return np.clip(np.asarray(srgb) * 0.28, 0.0, 1.0)


def palette_linear(spec: GarmentSpec) -> np.ndarray:
    """``[3, 3]`` linear RGB: main colour, second colour, accent (the spec's when given, else derived)."""
    colors = [np.asarray(c.srgb, dtype=np.float64) for c in spec.colors]
    main = colors[0]
    second = colors[1] if len(colors) > 1 else contrast_color(main)
    accent = colors[2] if len(colors) > 2 else 0.5 * (main + second) * np.array([0.9, 1.0, 0.8])
    return srgb_to_linear(np.stack([main, second, np.clip(accent, 0, 1)]))
