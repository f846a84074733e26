"""Named quality presets: every number the paper or its reference code fixes lives here.

Each field's comment gives the paper / reference value beside ours (``ref:``), so a reader can see where we
deviate for 2 CPU cores and why. Presets are frozen: they travel in job payloads and must not change under a job.
Variants are made with ``dataclasses.replace``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from pipeline.errors import InvalidInput


@dataclass(frozen=True)
class TemplateConfig:
    """Parametric template (paper §3.1; ref: a UDF latent-diffusion model, not released cleanly)."""

    vertex_budget: int = 3000
    """Target vertex count of the template mesh (about 3k draft, 10k standard, 25k high)."""
    min_clearance_m: float = 0.003
    """Smallest allowed gap between garment and body at rest."""


@dataclass(frozen=True)
class ExportConfig:
    preview_size_px: int = 512
    """Side of the square preview.png."""


@dataclass(frozen=True)
class Preset:
    name: str
    template: TemplateConfig = field(default_factory=TemplateConfig)
    export: ExportConfig = field(default_factory=ExportConfig)


PRESETS: dict[str, Preset] = {
    "draft": Preset(name="draft", template=TemplateConfig(vertex_budget=3000), export=ExportConfig(512)),
    "standard": Preset(name="standard", template=TemplateConfig(vertex_budget=10000), export=ExportConfig(768)),
    "high": Preset(name="high", template=TemplateConfig(vertex_budget=25000), export=ExportConfig(1024)),
}

DEFAULT_PRESET = "draft"


def get_preset(name: str) -> Preset:
    """The preset called ``name``; an unknown name is refused with the list of known ones."""
    try:
        return PRESETS[name]
    except KeyError:
        known = ", ".join(PRESETS)
        raise InvalidInput(f"preset: unknown preset {name!r}; expected one of {known}", field="preset") from None
