"""The embedded normal estimator: the Gaussians' own rendered normals, normalised."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import torch

from pipeline.errors import InvalidInput
from pipeline.guidance.plugins import Plugin
from pipeline.normals.base import NormalEstimator, NormalInputs, unit_or_zero


@dataclass(frozen=True)
class EmbeddedNormalsOptions:
    min_alpha: float = 0.05
    """Pixels fainter than this get no normal."""


class RenderedNormals(NormalEstimator):
    """Normals composited from each Gaussian's shortest axis (needs ``rendered_normals``)."""

    def __init__(self, options: EmbeddedNormalsOptions | None = None) -> None:
        self.options = options or EmbeddedNormalsOptions()

    def estimate(self, inputs: NormalInputs) -> torch.Tensor:
        if inputs.rendered_normals is None:
            raise InvalidInput("normals: the embedded estimator needs normals rendered from the Gaussians",
                               field="normals")
        seen = (inputs.alpha >= self.options.min_alpha)[..., None]
        return torch.where(seen, unit_or_zero(inputs.rendered_normals), torch.zeros_like(inputs.rendered_normals))


def _factory(options: EmbeddedNormalsOptions, **context: Any) -> RenderedNormals:
    return RenderedNormals(options)


PLUGIN = Plugin("embedded", EmbeddedNormalsOptions, _factory, "normals rendered from the Gaussians")
