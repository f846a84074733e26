"""The embedded guidance plug-in: target views of the teacher (the dressed template refined and displaced by its
relief, pipeline.guidance.embedded.teacher), and the loss against them; ``truth()`` hands the teacher to scoring."""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
import torch.nn.functional as F

from pipeline.geometry.normals import vertex_normals
from pipeline.guidance.base import Guidance, GuidanceLoss, GuidanceScene, GuidanceTruth, RenderedViews
from pipeline.guidance.embedded.chart import GarmentFrame
from pipeline.guidance.embedded.surface import SurfaceLook, calibrated, lit_srgb
from pipeline.guidance.embedded.teacher import MAX_FACES, TARGET_EDGE_M, TeacherTruth, build_teacher
from pipeline.guidance.plugins import Plugin
from pipeline.render._threads import parallel_kernels_allowed
from pipeline.render.cameras import Cameras
from pipeline.render.mesh_raster import interpolate, rasterize

DEPTH_SCALE_M = 0.005
"""Depth differences are measured in units of this (about the relief's largest step, the collar's): a depth term
of 1 is a mean error of one such step."""
INIT_FOOTPRINT_M = 0.004
"""Footprint used for colours sampled at Gaussian centres (about the initial Gaussian spacing)."""


@dataclass(frozen=True)
class EmbeddedOptions:
    """Job options of the ``embedded`` guidance (``guidance.<name>=...``)."""

    supersample: int = 2
    """Reference (scoring) views are rendered at this many samples per pixel side and averaged (soft edges)."""
    train_supersample: int = 2
    """Samples per pixel side of the training targets (1: hard edges at a quarter of the cost, and 0.2-0.4 dB
    lower held-out PSNR: the Gaussians learnt aliased edges the scoring views do not have)."""
    premultiplied_weight: float = 0.5
    """Share of the RGB L1 taken on premultiplied colour (as over black) rather than over the background; keeps
    prints the background's colour opaque (white stripes lost opacity and mask IoU fell to 0.93 without it)."""
    mask_weight: float = 3.0
    """Weight of the alpha-vs-coverage MSE in the loss (was 1: thin white dots on a black dress left mask IoU at
    0.962; 3 gives 0.972 there for 0.1-0.5 dB of held-out PSNR on the prints)."""
    normal_weight: float = 0.05
    """Weight of the (1 - cos) normal term in the loss."""
    depth_weight: float = 0.0
    """Weight of the depth term: mean |rendered depth - teacher depth| / ``DEPTH_SCALE_M`` on the pixels the teacher
    covers fully. Off by default: at 0.05 the draft Gaussians' depth came nearer the teacher than the template's
    (median 2.1-2.2 mm vs 3.0-3.4 on the pleated skirt and the shirt), but their masks spilled past the teacher's and
    the deformer's mask-driven coarse mesh followed them out (shirt 2.09 -> 2.40 mm; BENCHMARKS.md, Deformer, the
    real chain)."""
    background: float = 1.0
    """Grey level of the background the views are composited over (white, as SDS models expect)."""
    teacher_edge_m: float = TARGET_EDGE_M
    """The teacher's mean edge: the template is subdivided until it is this fine (or reaches teacher_max_faces)."""
    teacher_max_faces: int = MAX_FACES
    """The most triangles the teacher may have."""


@dataclass
class TargetViews:
    """What the guide says the garment looks like from ``B`` cameras."""

    rgb: torch.Tensor
    """``[B, H, W, 3]`` sRGB in [0, 1], composited over the background."""
    alpha: torch.Tensor
    """``[B, H, W]`` coverage in [0, 1] (fractional on silhouette pixels)."""
    normals: torch.Tensor
    """``[B, H, W, 3]`` world normals facing the camera, times coverage (zero on background)."""
    depth: torch.Tensor | None = None
    """``[B, H, W]`` camera depth of the teacher (metres, averaged over the covered samples; 0 on background)."""


class EmbeddedGuidance(Guidance):
    """The template dressed procedurally after the spec; views of its teacher surface through the mesh rasterizer."""

    def __init__(self, scene: GuidanceScene, options: EmbeddedOptions | None = None) -> None:
        self.options = options or EmbeddedOptions()
        self.background_rgb = (self.options.background,) * 3
        self.scene = scene
        self.vertices = np.asarray(scene.vertices_m, dtype=np.float64)
        self.faces = np.asarray(scene.faces, dtype=np.int64)
        self.normals = vertex_normals(self.vertices, self.faces)
        frame = GarmentFrame.from_mesh(self.vertices, scene.openings)
        self.look = calibrated(SurfaceLook.create(scene.spec, frame, scene.seed, scene.print_chart), self.normals)
        # The views show the teacher (displaced) and are shaded at its rest points on the template.
        self._teacher = build_teacher(self.look, self.vertices, self.faces, self.normals,
                                      self.options.teacher_edge_m, self.options.teacher_max_faces)
        self._verts_t = torch.from_numpy(self._teacher.vertices_m).float()
        self._faces_t = torch.from_numpy(self._teacher.faces)
        self._rest_t = torch.from_numpy(self._teacher.rest_m).float()
        self._normals_t = torch.from_numpy(self._teacher.rest_normals).float()
        self._cache: dict[bytes, TargetViews] = {}

    def render_targets(self, cameras: Cameras, supersample: int | None = None) -> TargetViews:
        """Target RGB, coverage and normals for ``cameras``, each view rendered once and cached."""
        ss = max(int(self.options.supersample if supersample is None else supersample), 1)
        keys = [_camera_key(cameras[i]) + bytes([ss]) for i in range(len(cameras))]
        missing = [i for i, key in enumerate(keys) if key not in self._cache]
        if missing:
            fresh = self._render(cameras[missing], ss)
            for j, i in enumerate(missing):
                self._cache[keys[i]] = TargetViews(fresh.rgb[j], fresh.alpha[j], fresh.normals[j], fresh.depth[j])
        views = [self._cache[key] for key in keys]
        return TargetViews(torch.stack([v.rgb for v in views]), torch.stack([v.alpha for v in views]),
                           torch.stack([v.normals for v in views]), torch.stack([v.depth for v in views]))

    def prepare(self, cameras: Cameras) -> None:
        """Render and cache the training targets of ``cameras`` on threads of its own: the shading is
        numpy that releases the GIL, so two threads nearly halve the ~3.3 s a draft stage spent on them one by one.
        Each view's target is the same bits however the views are grouped."""
        ss = self.options.train_supersample
        workers = os.cpu_count() or 1
        if workers == 1 or not parallel_kernels_allowed():
            for i in range(len(cameras)):
                self.render_targets(cameras[[i]], ss)
            return
        # Its own threads, one view per task: the rasterizer inside splits work over the shared render pool, which
        # an outer task holding that pool's only worker would deadlock.
        with ThreadPoolExecutor(max_workers=workers, thread_name_prefix="guide-targets") as pool:
            list(pool.map(lambda i: self.render_targets(cameras[[i]], ss), range(len(cameras))))

    @torch.no_grad()
    def _render(self, cameras: Cameras, ss: int) -> TargetViews:
        hi = cameras.scaled(ss)
        raster = rasterize(self._verts_t, self._faces_t, cameras=hi)
        b, h, w = raster.shape
        points = interpolate(self._rest_t, raster).reshape(-1, 3)[raster.fg_index].double().numpy()
        normals = interpolate(self._normals_t, raster).reshape(-1, 3)[raster.fg_index].double().numpy()
        normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
        view = raster.fg_view.numpy()
        depth = raster.depth.reshape(-1)[raster.fg_index].double().numpy()
        footprint = depth / hi.fx.double().numpy()[view]
        colour, bent = lit_srgb(self.look, points, normals, footprint)
        to_camera = hi.centers.double().numpy()[view] - points
        bent = np.where(((bent * to_camera).sum(-1) < 0)[:, None], -bent, bent)
        rgb = torch.full((b * h * w, 3), float(self.options.background), dtype=torch.float64)
        nrm = torch.zeros((b * h * w, 3), dtype=torch.float64)
        cov = torch.zeros(b * h * w, dtype=torch.float64)
        rgb[raster.fg_index] = torch.from_numpy(colour)
        nrm[raster.fg_index] = torch.from_numpy(bent)
        cov[raster.fg_index] = 1.0
        alpha = _box_down(cov.reshape(b, h, w, 1), ss)[..., 0]
        depth_sum = _box_down(raster.depth.double().reshape(b, h, w, 1), ss)[..., 0]
        return TargetViews(
            rgb=_box_down(rgb.reshape(b, h, w, 3), ss).float(),
            alpha=alpha.float(),
            normals=_box_down(nrm.reshape(b, h, w, 3), ss).float(),
            depth=torch.where(alpha > 0, depth_sum / alpha.clamp_min(1e-9), 0.0).float(),
        )

    def reference_views(self, cameras: Cameras) -> RenderedViews:
        target = self.render_targets(cameras)
        return RenderedViews(cameras, target.rgb, target.alpha, target.normals, target.depth)

    def loss(self, views: RenderedViews, step_fraction: float) -> GuidanceLoss:
        target = self.render_targets(views.cameras, self.options.train_supersample)
        rgb_l1 = (views.rgb - target.rgb).abs().mean()
        w = self.options.premultiplied_weight
        if w > 0:
            # Over white alone, a white print can go transparent for free (it shows the white background): the same
            # colours taken off the background (as over black) charge for every missing bit of opacity.
            bg = float(self.options.background)
            mine = views.rgb - (1.0 - views.alpha)[..., None] * bg
            theirs = target.rgb - (1.0 - target.alpha)[..., None] * bg
            rgb_l1 = (1.0 - w) * rgb_l1 + w * (mine - theirs).abs().mean()
        mask_mse = F.mse_loss(views.alpha, target.alpha)
        total = rgb_l1 + self.options.mask_weight * mask_mse
        terms = {"rgb_l1": float(rgb_l1.detach()), "mask_mse": float(mask_mse.detach())}
        if views.normals is not None and self.options.normal_weight > 0:
            cos = F.cosine_similarity(views.normals, target.normals, dim=-1, eps=1e-6)
            normal = ((1.0 - cos) * target.alpha).sum() / target.alpha.sum().clamp_min(1.0)
            total = total + self.options.normal_weight * normal
            terms["normal"] = float(normal.detach())
        if views.depth is not None and self.options.depth_weight > 0 and target.depth is not None:
            # Only where the teacher covers the pixel whole: a silhouette pixel's depth mixes garment and nothing.
            full = (target.alpha >= 0.99) & (views.alpha > 0.5)
            depth = ((views.depth - target.depth).abs() * full).sum() / full.sum().clamp_min(1) / DEPTH_SCALE_M
            total = total + self.options.depth_weight * depth
            terms["depth"] = float(depth.detach())
        return GuidanceLoss(total=total, terms=terms)

    def surface_rgb(self, points_m: np.ndarray, normals: np.ndarray, footprint_m: float = INIT_FOOTPRINT_M) -> np.ndarray:
        colour, _ = lit_srgb(self.look, np.asarray(points_m, np.float64), np.asarray(normals, np.float64),
                             np.full(len(points_m), float(footprint_m)))
        return colour

    def truth(self) -> GuidanceTruth:
        """The teacher surface and its true albedo (for metrics and benchmarks only)."""
        return TeacherTruth(self._teacher, self.look)

    def metrics(self) -> dict[str, Any]:
        spec = self.scene.spec
        return {"kind": "embedded", "material": spec.material, "pattern": spec.pattern, "details": list(spec.details),
                "teacher_faces": int(len(self._teacher.faces)),
                "teacher_relief_mm": {"mean_abs": round(float(np.abs(self._teacher.height_m).mean()) * 1e3, 3),
                                      "max": round(float(np.abs(self._teacher.height_m).max()) * 1e3, 3)}}


def _box_down(image: torch.Tensor, factor: int) -> torch.Tensor:
    """Average ``factor x factor`` pixel blocks of ``[B, H, W, C]``."""
    if factor == 1:
        return image
    b, h, w, c = image.shape
    return image.reshape(b, h // factor, factor, w // factor, factor, c).mean(dim=(2, 4))


def _camera_key(cameras: Cameras) -> bytes:
    parts = [cameras.world_to_cam, cameras.fx, cameras.fy, cameras.cx, cameras.cy]
    head = np.array([cameras.width, cameras.height], dtype=np.int64).tobytes()
    return head + b"".join(p.detach().cpu().numpy().tobytes() for p in parts)


def _factory(options: EmbeddedOptions, *, scene: GuidanceScene, preset: Any = None) -> EmbeddedGuidance:
    return EmbeddedGuidance(scene, options)


PLUGIN = Plugin(
    name="embedded",
    options_cls=EmbeddedOptions,
    factory=_factory,
    summary="procedural fabric, pattern and details on the template, rendered as targets (no weights needed)",
)
