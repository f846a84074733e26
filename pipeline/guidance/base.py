"""The guidance contract: what the Gaussian stage optimises against, whichever plug-in supplies it.

A guidance looks at views rendered from the current 3D representation and returns a differentiable loss (paper
§3.2: SDS under a frozen text-to-image model; here also the embedded procedural guide). Later stages only see the
views rendered afterwards, so nothing downstream can tell which guidance ran.
"""

from __future__ import annotations

import abc
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import torch

from pipeline.parse.spec import GarmentSpec
from pipeline.render.cameras import Cameras

if TYPE_CHECKING:
    from pipeline.render.splat_ply import SplatCloud


@dataclass(frozen=True)
class GuidanceScene:
    """What a guidance may know about the garment: the spec, the template surface and its openings."""

    spec: GarmentSpec
    vertices_m: np.ndarray
    """``[V, 3]`` float template vertices, metres, Y up."""
    faces: np.ndarray
    """``[F, 3]`` int template triangles."""
    openings: Mapping[str, np.ndarray] = field(default_factory=dict)
    """Opening label (``neck``, ``arm_l``, ``waist``, ``hem`` ...) -> ``[K]`` vertex ids of its boundary loop."""
    seed: int = 0
    workdir: Path | None = None
    print_chart: Any = None
    """A sewn template's pattern coordinates at surface points (``PanelChart``), or None: prints then wrap
    round the garment on a cylindrical chart."""
    """The stage's working folder, where a job's own inputs lie (an uploaded capture), or None outside a stage."""


@dataclass
class RenderedViews:
    """Views of the current 3D representation, as the renderer produced them (all differentiable)."""

    cameras: Cameras
    rgb: torch.Tensor
    """``[B, H, W, 3]`` colour in [0, 1], composited over ``background``."""
    alpha: torch.Tensor
    """``[B, H, W]`` accumulated opacity in [0, 1]."""
    normals: torch.Tensor | None = None
    """``[B, H, W, 3]`` world-space normals composited by opacity (not unit length at soft edges), if rendered."""
    depth: torch.Tensor | None = None
    """``[B, H, W]`` camera depth (metres, opacity-weighted mean of the visible Gaussians; 0 where nothing is), if
    rendered. A guide that knows the garment's depth (the embedded teacher) fits it; an image guide ignores it."""


@dataclass
class GuidanceLoss:
    """A guidance's verdict on one batch: ``total`` to back-propagate and plain-number ``terms`` to log."""

    total: torch.Tensor
    terms: dict[str, float] = field(default_factory=dict)


class GuidanceTruth:
    """What a guidance's views were made from, for scoring only: a surface (metres, Y up) and its true albedo.

    Metrics and benchmarks read it through ``Guidance.truth()``; no optimiser may (the stages see only views).
    """

    def __init__(self, vertices_m: np.ndarray, faces: np.ndarray) -> None:
        self.vertices_m = np.asarray(vertices_m, dtype=np.float64)
        self.faces = np.asarray(faces, dtype=np.int64)

    def albedo_srgb(self, points_m: np.ndarray, footprint_m: float | None = None) -> np.ndarray | None:
        """``[N, 3]`` true albedo (sRGB, [0, 1]) at points on the surface, or None when the truth has none."""
        return None


class Guidance(abc.ABC):
    """A plug-in that scores rendered views. ``step_fraction`` (0..1) is how far the optimisation has come."""

    background_rgb: tuple[float, float, float] = (1.0, 1.0, 1.0)
    """The colour the renderer must composite over (SDS models expect a white studio background)."""
    rasterize_mode: str = "antialiased"
    """How the renderer draws this guidance's Gaussians (see ``render_gaussians``)."""

    @abc.abstractmethod
    def loss(self, views: RenderedViews, step_fraction: float) -> GuidanceLoss:
        """Differentiable loss for ``views``."""

    def surface_rgb(self, points_m: np.ndarray, normals: np.ndarray, footprint_m: float = 0.004) -> np.ndarray | None:
        """Colour ``[N, 3]`` the guide expects at surface points ``[N, 3]``, or None when it cannot say.

        ``footprint_m`` is the size of surface each point stands for: detail finer than it is averaged away.

        Lets the Gaussian stage start from the guide's colours where the guide is a 3D field (embedded); an
        image-space guide (diffusion) returns None and the Gaussians start grey.
        """
        return None

    def reference_views(self, cameras: Cameras) -> RenderedViews | None:
        """What the garment should look like from ``cameras``, where the guide can say (embedded); else None.

        The Gaussian stage scores its output views against these (held-out PSNR and mask IoU in metrics.json).
        """
        return None

    def prepare(self, cameras: Cameras) -> None:
        """Called once with every training camera before the first step, so a guide with per-view targets can
        make them all at once (the embedded guide renders them on the render threads); the default does nothing."""

    def given_gaussians(self) -> "SplatCloud | None":
        """Gaussians the guidance supplies as they are (the user's capture, aligned to the body), or None.

        When it returns some, the Gaussian stage writes them and renders its views from them instead of fitting
        Gaussians of its own: a capture is already a radiance field fitted to real photographs, and re-fitting one
        to its own renders could only lose detail and cost time.
        """
        return None

    def after_backward(self) -> None:
        """Called after each backward pass: a guidance with weights of its own (VSD's LoRA) steps them here."""

    def truth(self) -> GuidanceTruth | None:
        """The surface the guidance's views show, for scoring a stage's output (metrics.json, benchmarks), or None
        when the guidance has none (diffusion). Never called while optimising: a stage fits views only."""
        return None

    def metrics(self) -> dict[str, Any]:
        """Plain numbers describing the guidance (names, model folder ...) for metrics.json."""
        return {}
