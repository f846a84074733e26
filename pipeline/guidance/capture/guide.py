"""The ``capture`` guidance plug-in: the user's own 3D Gaussian splat of a real garment as the source of the views.

Job options: ``guidance=capture`` and ``capture=FILE`` (the command line copies FILE into the job's folder as
``capture.ply`` / ``capture.spz``; the API takes it as an upload), and, all optional:

- ``capture.up``: the capture's up axis in its own frame, ``+x`` ... ``-z`` or ``x,y,z`` (default: estimated);
- ``capture.scale``: metres per capture unit (default: estimated so that the garment fits the body);
- ``capture.offset_m``: ``x,y,z`` metres added to the aligned capture's position (default ``0,0,0``);
- ``capture.anchor``: ``top`` (scale and position from where the garment hangs: waist or shoulders) or ``whole``;
- ``capture.min_opacity``: Gaussians fainter than this are dropped as floaters (default 0.05);
- ``capture.rasterize``: ``classic`` (3DGS's own filter, what common trainers fit with; default) or ``antialiased``.

The garment's kind comes from the prompt: the template stage has already cut and placed that kind of garment on
the body, and the capture is aligned onto it (pipeline.guidance.capture.align). The Gaussian stage then uses the
capture's Gaussians as its output (``given_gaussians``), rendered as the 24 guidance views that the deformer and
the texture stage read; nothing downstream knows the views came from a scan.

Only the capture's view-independent colour (SH band 0) is kept: higher bands hold the capture room's lighting and
reflections, which a garment's albedo texture must not bake in (and rotating them with the alignment would need
the Wigner matrices of each band for no gain in the views).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F
import trimesh
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from pipeline.errors import InvalidInput
from pipeline.guidance.base import Guidance, GuidanceLoss, GuidanceScene, RenderedViews
from pipeline.guidance.capture.align import AlignSettings, Alignment, Similarity, align_capture
from pipeline.guidance.capture.crop import CropReport, CropSettings, crop_garment
from pipeline.guidance.capture.io import CAPTURE_FIELD, capture_format, find_capture, read_capture, subset
from pipeline.guidance.plugins import Plugin
from pipeline.render.cameras import Cameras
from pipeline.render.gaussian_project import SH_C0
from pipeline.render.splat_ply import SplatCloud

TEMPLATE_SAMPLES = 20000
_AXES = {"+x": (1, 0, 0), "-x": (-1, 0, 0), "+y": (0, 1, 0), "-y": (0, -1, 0), "+z": (0, 0, 1), "-z": (0, 0, -1)}


@dataclass(frozen=True)
class CaptureOptions:
    """The ``capture.*`` job options (see the module doc)."""

    up: str = ""
    scale: float | None = None
    offset_m: str = "0,0,0"
    anchor: str = "top"
    min_opacity: float = 0.05
    rasterize: str = "classic"


def _vector(text: str, field: str) -> np.ndarray:
    key = text.strip().lower()
    if key in _AXES:
        return np.asarray(_AXES[key], float)
    try:
        values = np.asarray([float(v) for v in key.split(",")], float)
    except ValueError:
        values = np.zeros(0)
    if values.shape != (3,) or not np.isfinite(values).all():
        raise InvalidInput(f"{field}: expected +x, -x, +y, -y, +z, -z or three numbers 'x,y,z', got {text!r}",
                           field=field)
    return values


def align_settings(options: CaptureOptions) -> AlignSettings:
    """The alignment's overrides from the job options; a bad value is refused naming its option."""
    up = None
    if options.up.strip():
        up = _vector(options.up, "capture.up")
        if np.linalg.norm(up) < 1e-9:
            raise InvalidInput("capture.up: expected a non-zero direction, got 0,0,0", field="capture.up")
        up = up / np.linalg.norm(up)
    if options.scale is not None and not (np.isfinite(options.scale) and options.scale > 0):
        raise InvalidInput(f"capture.scale: expected metres per capture unit > 0, got {options.scale}",
                           field="capture.scale")
    if options.anchor not in ("top", "whole"):
        raise InvalidInput(f"capture.anchor: expected top or whole, got {options.anchor!r}", field="capture.anchor")
    return AlignSettings(up=up, scale=options.scale, offset_m=tuple(_vector(options.offset_m, "capture.offset_m")),
                         anchor=options.anchor)


def crop_settings(options: CaptureOptions) -> CropSettings:
    if not 0.0 <= options.min_opacity < 1.0:
        raise InvalidInput(f"capture.min_opacity: expected a number in [0, 1), got {options.min_opacity}",
                           field="capture.min_opacity")
    return CropSettings(min_opacity=options.min_opacity)


def cropped_capture(cloud: SplatCloud, settings: CropSettings) -> tuple[SplatCloud, CropReport]:
    """The garment's Gaussians of a capture (see ``crop_garment``)."""
    keep, report = crop_garment(cloud.means.numpy().astype(np.float64), cloud.scales.numpy().astype(np.float64),
                                cloud.opacities.numpy().astype(np.float64), settings)
    return subset(cloud, keep), report


def transformed(cloud: SplatCloud, sim: Similarity) -> SplatCloud:
    """``cloud`` moved by ``sim``: centres and sizes scaled, each Gaussian's rotation composed with the alignment's,
    colour reduced to SH band 0 (see the module doc)."""
    quats = cloud.quats.double().numpy()
    quats = quats / np.maximum(np.linalg.norm(quats, axis=1, keepdims=True), 1e-12)
    turned = Rotation.from_matrix(sim.rotation) * Rotation.from_quat(quats[:, [1, 2, 3, 0]])
    xyzw = turned.as_quat()
    return SplatCloud(
        means=torch.from_numpy(sim.apply(cloud.means.double().numpy())).float(),
        quats=torch.from_numpy(xyzw[:, [3, 0, 1, 2]]).float(),
        scales=cloud.scales * float(sim.scale),
        opacities=cloud.opacities.clone(),
        sh=cloud.sh[:, :1].clone(),
    )


def template_samples(vertices: np.ndarray, faces: np.ndarray, count: int, seed: int) -> np.ndarray:
    mesh = trimesh.Trimesh(np.asarray(vertices, float), np.asarray(faces), process=False)
    points, _ = trimesh.sample.sample_surface(mesh, count, seed=seed)
    return np.asarray(points)


class CaptureGuidance(Guidance):
    """A capture read, cropped and aligned onto the scene's template; its Gaussians are the stage's output."""

    def __init__(self, scene: GuidanceScene, options: CaptureOptions | None = None) -> None:
        self.options = options or CaptureOptions()
        if self.options.rasterize not in ("classic", "antialiased"):
            raise InvalidInput(f"capture.rasterize: expected classic or antialiased, got {self.options.rasterize!r}",
                               field="capture.rasterize")
        self.rasterize_mode = self.options.rasterize
        if scene.workdir is None:
            raise InvalidInput(f"{CAPTURE_FIELD}: guidance=capture runs inside a job, which holds the capture",
                               field=CAPTURE_FIELD)
        self.scene = scene
        path = find_capture(scene.workdir)
        self.seconds: dict[str, float] = {}
        started = time.perf_counter()
        self.format = capture_format(path)
        raw = read_capture(path)
        self.input_count, self.input_sh_degree = len(raw), int(round(np.sqrt(raw.sh.shape[1]))) - 1
        self.seconds["read"] = time.perf_counter() - started
        started = time.perf_counter()
        garment, self.crop_report = cropped_capture(raw, crop_settings(self.options))
        self.seconds["crop"] = time.perf_counter() - started
        started = time.perf_counter()
        template_points = template_samples(scene.vertices_m, scene.faces, TEMPLATE_SAMPLES, scene.seed)
        self.alignment: Alignment = align_capture(garment.means.double().numpy(), template_points,
                                                  align_settings(self.options), scene.seed)
        self.cloud = transformed(garment, self.alignment.similarity)
        self.seconds["align"] = time.perf_counter() - started
        self._colours = (0.5 + SH_C0 * self.cloud.sh[:, 0]).clamp(0, 1)
        self._tree: cKDTree | None = None
        self._cache: dict[bytes, RenderedViews] = {}

    def given_gaussians(self) -> SplatCloud:
        return self.cloud

    def colours(self) -> torch.Tensor:
        """``[N, 3]`` view-independent RGB of the aligned Gaussians."""
        return self._colours

    @torch.no_grad()
    def reference_views(self, cameras: Cameras) -> RenderedViews:
        """The aligned capture rendered from ``cameras`` over the background (cached per camera set)."""
        from pipeline.render.gaussians import render_gaussians

        key = b"".join(t.detach().numpy().tobytes() for t in (cameras.world_to_cam, cameras.fx, cameras.fy)) \
            + np.array([cameras.width, cameras.height]).tobytes()
        if key not in self._cache:
            c = self.cloud
            out = render_gaussians(c.means, c.quats, c.scales, c.opacities, self._colours, cameras,
                                   self.background_rgb, rasterize_mode=self.rasterize_mode)
            self._cache[key] = RenderedViews(cameras, out["rgb"], out["alpha"], out["normal"])
        return self._cache[key]

    def loss(self, views: RenderedViews, step_fraction: float) -> GuidanceLoss:
        """L1 colour and squared coverage error against the capture's own renders from the same cameras: what
        Gaussians fitted to a capture (a distillation into fewer of them) would minimise."""
        target = self.reference_views(views.cameras)
        rgb_l1 = (views.rgb - target.rgb).abs().mean()
        mask_mse = F.mse_loss(views.alpha, target.alpha)
        return GuidanceLoss(total=rgb_l1 + mask_mse,
                            terms={"rgb_l1": float(rgb_l1.detach()), "mask_mse": float(mask_mse.detach())})

    def surface_rgb(self, points_m: np.ndarray, normals: np.ndarray, footprint_m: float = 0.004) -> np.ndarray:
        """Opacity-weighted colour of the capture's 4 Gaussians nearest each point."""
        if self._tree is None:
            self._tree = cKDTree(self.cloud.means.double().numpy())
        _, ids = self._tree.query(np.asarray(points_m, float), k=4)
        weights = self.cloud.opacities.double().numpy()[ids]
        colours = self._colours.double().numpy()[ids]
        return (colours * weights[..., None]).sum(1) / np.maximum(weights.sum(1, keepdims=True), 1e-12)

    def metrics(self) -> dict[str, Any]:
        return {"kind": "capture", "format": self.format, "gaussians_in": self.input_count,
                "sh_degree_in": self.input_sh_degree, "gaussians_kept": len(self.cloud),
                "crop": self.crop_report.as_dict(), "alignment": self.alignment.as_dict(),
                "rasterize": self.rasterize_mode,
                "seconds": {k: round(v, 3) for k, v in self.seconds.items()}}


def _factory(options: CaptureOptions, *, scene: GuidanceScene, preset: Any = None) -> CaptureGuidance:
    return CaptureGuidance(scene, options)


PLUGIN = Plugin(
    name="capture",
    options_cls=CaptureOptions,
    factory=_factory,
    summary="the user's own 3D Gaussian splat of a real garment (3DGS .ply or .spz), aligned to the body",
    option_prefixes=("capture",),
)


def capture_options(job_options: dict[str, Any]) -> CaptureOptions:
    """The ``capture.*`` options of a job, parsed (a bad key or value is refused naming it)."""
    from pipeline.guidance.plugins import build_options, options_under

    return build_options(CaptureOptions, options_under(job_options, CAPTURE_FIELD)[1], f"{CAPTURE_FIELD}.")


def check_capture(path: Path, job_options: dict[str, Any]) -> dict[str, Any]:
    """Everything about a capture that can be checked before the template exists: its format, that it holds
    Gaussians, a garment-sized cluster among them, and the ``capture.*`` options. Returns a summary; refuses a bad
    capture with an ``InvalidInput`` naming ``capture`` (or the option)."""
    options = capture_options(job_options)
    align_settings(options)
    fmt = capture_format(path)
    cloud = read_capture(path)
    garment, report = cropped_capture(cloud, crop_settings(options))
    return {"format": fmt, "gaussians": len(cloud), "garment_gaussians": len(garment), "crop": report.as_dict()}


def check_capture_choice(job_options: dict[str, Any], has_file: bool) -> None:
    """A capture file and ``guidance=capture`` go together: either alone is refused, naming the field."""
    chosen = job_options.get("guidance")
    if chosen == "capture" and not has_file:
        raise InvalidInput(f"{CAPTURE_FIELD}: guidance=capture needs a capture file (a 3DGS .ply or .spz)",
                           field=CAPTURE_FIELD)
    if has_file and chosen != "capture":
        raise InvalidInput(f"{CAPTURE_FIELD}: a capture was given but guidance is {chosen or 'embedded'}; "
                           "choose guidance=capture to use it", field=CAPTURE_FIELD)
