"""Named colours for prompts: CSS/X11 names plus the names fashion uses, and modifiers applied in CIELAB.

Colour values are sRGB, gamma-encoded, 0..1 per channel. Names are looked up with their words run together
("navy blue" -> ``navyblue``, "dark olive green" -> ``darkolivegreen``), which is how CSS spells them.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache

import numpy as np
import webcolors

SRGB = tuple[float, float, float]

# Fashion names CSS lacks, and the few where CSS means something else than a shop does (CSS khaki is a pale
# yellow; trousers called khaki are a greyish tan). Values are the usual swatch for the name.
FASHION_COLORS_HEX: dict[str, str] = {
    "burgundy": "#800020",
    "wine": "#722f37",
    "winered": "#722f37",
    "oxblood": "#4a0000",
    "cherry": "#d2042d",
    "cherryred": "#d2042d",
    "scarlet": "#ff2400",
    "ruby": "#9b111e",
    "brickred": "#cb4154",
    "rust": "#b7410e",
    "terracotta": "#e2725b",
    "mustard": "#e1ad01",
    "mustardyellow": "#e1ad01",
    "ochre": "#cc7722",
    "lemon": "#fff44f",
    "khaki": "#c3b091",
    "camel": "#c19a6b",
    "sand": "#c2b280",
    "stone": "#928e85",
    "taupe": "#8b8589",
    "nude": "#e3bc9a",
    "champagne": "#f7e7ce",
    "cream": "#fffdd0",
    "offwhite": "#faf9f6",
    "ecru": "#c2b280",
    "charcoal": "#36454f",
    "charcoalgrey": "#36454f",
    "charcoalgray": "#36454f",
    "heathergrey": "#9aa0a6",
    "heathergray": "#9aa0a6",
    "ashgrey": "#b2beb5",
    "ashgray": "#b2beb5",
    "jetblack": "#0a0a0a",
    "navyblue": "#000080",
    "babyblue": "#89cff0",
    "powderblue": "#b0e0e6",
    "cobalt": "#0047ab",
    "cobaltblue": "#0047ab",
    "sapphire": "#0f52ba",
    "denim": "#1560bd",
    "denimblue": "#1560bd",
    "electricblue": "#7df9ff",
    "emerald": "#50c878",
    "emeraldgreen": "#50c878",
    "bottlegreen": "#006a4e",
    "huntergreen": "#355e3b",
    "sage": "#9caf88",
    "sagegreen": "#9caf88",
    "mint": "#98ff98",
    "mintgreen": "#98ff98",
    "olivegreen": "#708238",
    "armygreen": "#4b5320",
    "kellygreen": "#4cbb17",
    "lime": "#32cd32",
    "babypink": "#f4c2c2",
    "blush": "#de5d83",
    "blushpink": "#de5d83",
    "rose": "#e8a0b0",
    "dustyrose": "#c9a9a6",
    "fuchsiapink": "#ff77ff",
    "mauve": "#e0b0ff",
    "lilac": "#c8a2c8",
    "periwinkle": "#ccccff",
    "bronze": "#cd7f32",
    "copper": "#b87333",
    "rosegold": "#b76e79",
    "caramel": "#af6f09",
    "cognac": "#9a463d",
    "mocha": "#967969",
    "coffee": "#6f4e37",
    # Denim washes read as colours: "light-wash jeans" are light blue, "dark-wash" a deep indigo.
    "lightwash": "#add8e6",
    "midwash": "#5d89ba",
    "mediumwash": "#5d89ba",
    "darkwash": "#1f2f4f",
}

DISPLAY_NAMES: dict[str, str] = {
    "lightwash": "light blue",
    "midwash": "mid blue",
    "mediumwash": "mid blue",
    "darkwash": "dark indigo",
}
"""Keys whose words are not a colour's usual name ("light-wash" jeans are light blue)."""

# Words that name a colour by its run-together key but mean something else in a garment prompt.
NOT_COLORS: frozenset[str] = frozenset({"linen", "oldlace", "moccasin"})

# How each modifier moves a colour in CIELAB: (change of L* in 0..100 units, factor on chroma a*, b*).
# Lab, not RGB, so "light" and "dark" are even steps to the eye whatever the hue.
MODIFIERS: dict[str, tuple[float, float]] = {
    "light": (+22.0, 0.75),
    "pale": (+28.0, 0.5),
    "pastel": (+25.0, 0.45),
    "dark": (-22.0, 0.9),
    "deep": (-14.0, 1.15),
    "bright": (+4.0, 1.25),
    "vivid": (+2.0, 1.3),
    "muted": (0.0, 0.55),
    "dusty": (+2.0, 0.5),
}


@lru_cache(maxsize=1)
def color_table() -> dict[str, SRGB]:
    """Every known colour key (words run together, lower case) -> sRGB in 0..1."""
    table: dict[str, SRGB] = {}
    for name in webcolors.names("css3"):
        if name in NOT_COLORS:
            continue
        rgb = webcolors.name_to_rgb(name)
        table[name] = (rgb.red / 255.0, rgb.green / 255.0, rgb.blue / 255.0)
    for name, hex_value in FASHION_COLORS_HEX.items():
        rgb = webcolors.hex_to_rgb(hex_value)
        table[name] = (rgb.red / 255.0, rgb.green / 255.0, rgb.blue / 255.0)
    return table


def lookup_color(words: Sequence[str]) -> SRGB | None:
    """The sRGB of the colour these words name together ("navy", "blue" -> navy), or None."""
    return color_table().get("".join(words))


def color_name(words: Sequence[str]) -> str:
    """How a colour found under these words is named in the spec ("light", "wash" -> "light blue")."""
    return DISPLAY_NAMES.get("".join(words), " ".join(words))


def srgb_to_lab(srgb: Sequence[float]) -> np.ndarray:
    """sRGB (0..1, gamma-encoded) -> CIELAB under D65, shape [3]."""
    from skimage.color import rgb2lab

    return rgb2lab(np.asarray(srgb, dtype=np.float64).reshape(1, 1, 3)).reshape(3)


def _lab_to_linear_rgb(lab: Sequence[float]) -> np.ndarray:
    """CIELAB (D65) -> linear sRGB, unclipped, shape [3] (outside 0..1 means out of gamut)."""
    from skimage.color import lab2xyz
    from skimage.color.colorconv import rgb_from_xyz

    xyz = lab2xyz(np.asarray(lab, dtype=np.float64).reshape(1, 1, 3)).reshape(3)
    return rgb_from_xyz @ xyz


def _in_gamut(lab: Sequence[float]) -> bool:
    rgb = _lab_to_linear_rgb(lab)
    return bool(np.all(rgb >= -1e-6) and np.all(rgb <= 1.0 + 1e-6))


def lab_to_srgb(lab: Sequence[float]) -> SRGB:
    """CIELAB (D65) -> sRGB in 0..1; out-of-gamut colours lose chroma (hue and lightness kept) until they fit."""
    from skimage.color import lab2rgb

    lightness, a, b = (float(v) for v in lab)
    if not _in_gamut((lightness, a, b)):
        low, high = 0.0, 1.0  # chroma scale that fits / does not fit
        for _ in range(30):
            mid = 0.5 * (low + high)
            if _in_gamut((lightness, a * mid, b * mid)):
                low = mid
            else:
                high = mid
        a, b = a * low, b * low
    rgb = lab2rgb(np.asarray((lightness, a, b), dtype=np.float64).reshape(1, 1, 3)).reshape(3)
    r, g, bl = (float(c) for c in np.clip(rgb, 0.0, 1.0))
    return (r, g, bl)


def apply_modifier(srgb: Sequence[float], modifier: str) -> SRGB:
    """``srgb`` made light / dark / pale / deep / ... by moving it in CIELAB (perceptually even steps)."""
    dl, chroma_factor = MODIFIERS[modifier]
    lightness, a, b = srgb_to_lab(srgb)
    lightness = float(np.clip(lightness + dl, 4.0, 97.0))
    return lab_to_srgb((lightness, a * chroma_factor, b * chroma_factor))


def delta_e_2000(srgb_a: Sequence[float], srgb_b: Sequence[float]) -> float:
    """CIEDE2000 colour difference between two sRGB colours (about 2.3 is just noticeable)."""
    from skimage.color import deltaE_ciede2000

    return float(deltaE_ciede2000(srgb_to_lab(srgb_a), srgb_to_lab(srgb_b)))


def srgb_to_linear(srgb: Sequence[float]) -> SRGB:
    """Undo the sRGB transfer curve (IEC 61966-2-1): what glTF's baseColorFactor expects."""
    r, g, b = (float(v) for v in srgb_array_to_linear(np.asarray(srgb, dtype=np.float64)))
    return (r, g, b)


def srgb_array_to_linear(srgb: np.ndarray) -> np.ndarray:
    """``srgb_to_linear`` for an array of any shape (values 0..1)."""
    c = np.asarray(srgb, dtype=np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def linear_to_srgb(linear: np.ndarray) -> np.ndarray:
    """Apply the sRGB transfer curve to linear values in 0..1 (any shape): the inverse of ``srgb_to_linear``."""
    c = np.clip(np.asarray(linear, dtype=np.float64), 0.0, 1.0)
    return np.where(c <= 0.0031308, c * 12.92, 1.055 * c ** (1.0 / 2.4) - 0.055)


def relative_luminance(srgb: Sequence[float]) -> float:
    """Luminance Y (0..1) of an sRGB colour, for picking a contrasting second colour."""
    r, g, b = srgb_to_linear(srgb)
    return 0.2126 * r + 0.7152 * g + 0.0722 * b
