"""Small garment-like meshes for tests: an open, slightly flared tube (a skirt) with waist and hem loops."""

from __future__ import annotations

import numpy as np

from pipeline.guidance.base import GuidanceScene
from pipeline.parse.spec import GarmentSpec, NamedColor


def skirt_tube(rings: int = 28, segments: int = 72, top_y: float = 0.95, bottom_y: float = 0.5,
               top_r: float = 0.16, bottom_r: float = 0.24) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    """Vertices ``[V, 3]``, faces ``[F, 3]`` and openings {waist, hem} of an open truncated cone."""
    ys = np.linspace(top_y, bottom_y, rings)
    rs = np.linspace(top_r, bottom_r, rings)
    ang = np.arange(segments) * 2 * np.pi / segments
    verts = np.stack([
        np.outer(rs, np.sin(ang)).ravel(), np.repeat(ys, segments), np.outer(rs, np.cos(ang)).ravel()
    ], axis=1)
    faces = []
    for i in range(rings - 1):
        for j in range(segments):
            a, b = i * segments + j, i * segments + (j + 1) % segments
            c, d = a + segments, b + segments
            faces += [(a, c, b), (b, c, d)]
    openings = {"waist": np.arange(segments), "hem": (rings - 1) * segments + np.arange(segments)}
    return verts, np.asarray(faces, dtype=np.int64), openings


def make_spec(color=("red", (0.8, 0.1, 0.12)), material="cotton", pattern="solid", details=(),
              category="skirt", colors=None) -> GarmentSpec:
    named = tuple(NamedColor(n, tuple(c)) for n, c in (colors or [color]))
    return GarmentSpec(prompt=f"a {named[0].name} {material} {pattern} {category}", category=category, colors=named,
                       material=material, pattern=pattern, details=tuple(details), sleeve_length="none",
                       length="knee", fit="regular")


def skirt_scene(seed: int = 0, **spec_kwargs) -> GuidanceScene:
    verts, faces, openings = skirt_tube()
    return GuidanceScene(spec=make_spec(**spec_kwargs), vertices_m=verts, faces=faces, openings=openings, seed=seed)
