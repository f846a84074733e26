"""A template's openings (its boundary loops, labelled from the pattern) and the error a template that breaks its
guarantees raises.

Conventions: ``arm_l`` / ``leg_l`` are the garment's left, the +X side of a body facing +Z.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.errors import PipelineError


class TemplateError(PipelineError):
    """The template generator could not produce a garment meeting its guarantees (a bug, not a user error)."""

    code = "template_failed"


@dataclass(frozen=True)
class Opening:
    label: str
    loop: np.ndarray
    """Ordered vertex indices [L]."""
    perimeter_m: float
    center_m: np.ndarray

    def to_dict(self) -> dict:
        return {
            "label": self.label,
            "loop": [int(i) for i in self.loop],
            "perimeter_m": round(float(self.perimeter_m), 6),
            "center_m": [round(float(c), 6) for c in self.center_m],
        }
