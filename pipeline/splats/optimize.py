"""The optimisation loop: render a batch of training views, score them with the guidance, step, and run
density control and opacity resets on their schedule, at a coarse-to-fine render size."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import torch

from pipeline.guidance.base import Guidance, RenderedViews
from pipeline.presets import SplatsConfig
from pipeline.render.cameras import Cameras, random_views
from pipeline.render.gaussians import render_gaussians
from pipeline.splats.densify import GradientStats, densify_and_prune, make_optimizer, reset_opacity
from pipeline.splats.gaussians import GaussianSet


@dataclass(frozen=True)
class Framing:
    """Where the cameras look and from how far: the garment's bounding-sphere centre and radius."""

    center_m: tuple[float, float, float]
    radius_m: float
    fov_deg: float

    @classmethod
    def of(cls, vertices: np.ndarray, fov_deg: float) -> "Framing":
        lo, hi = vertices.min(axis=0), vertices.max(axis=0)
        center = 0.5 * (lo + hi)
        radius = float(np.linalg.norm(vertices - center, axis=1).max())
        return cls(tuple(float(c) for c in center), radius, fov_deg)

    @property
    def distance_m(self) -> float:
        """Distance at which the bounding sphere just fits the vertical field of view, with a small margin."""
        return 1.08 * self.radius_m / math.sin(math.radians(self.fov_deg) / 2)


@dataclass
class TrainLog:
    """What the loop did: counts, losses and the time per step."""

    steps: int = 0
    seconds: float = 0.0
    cpu_seconds: float = 0.0
    """Process CPU time of the loop (all threads): on a shared machine the figure that load does not inflate."""
    final_terms: dict[str, float] = field(default_factory=dict)
    density_rounds: list[dict[str, int]] = field(default_factory=list)

    @property
    def seconds_per_step(self) -> float:
        return self.seconds / max(self.steps, 1)

    @property
    def cpu_seconds_per_step(self) -> float:
        return self.cpu_seconds / max(self.steps, 1)


def resolution_at(config: SplatsConfig, fraction: float) -> int:
    """Render size for this point of training (the last schedule entry whose start has passed)."""
    size = config.resolution_schedule_px[0]
    for px, start in zip(config.resolution_schedule_px, config.resolution_steps_at):
        if fraction >= start:
            size = px
    return int(size)


def training_cameras(config: SplatsConfig, framing: Framing, seed: int) -> dict[int, Cameras]:
    """The fixed pool of training views at each scheduled size (same poses at every size)."""
    pools = {}
    d = framing.distance_m
    for px in dict.fromkeys(config.resolution_schedule_px):
        rng = np.random.default_rng(seed + 7919)
        pools[int(px)] = random_views(
            rng, config.train_view_pool, int(px), elevation_deg=config.train_elevation_deg,
            distance_m=(d * config.train_distance_scale[0], d * config.train_distance_scale[1]),
            fov_deg=(config.fov_deg, config.fov_deg), target=framing.center_m,
        )
    return pools


def render(gaussians: GaussianSet, cameras: Cameras, background: tuple[float, float, float]) -> dict[str, torch.Tensor]:
    """Render the current Gaussians (all outputs differentiable)."""
    return render_gaussians(
        gaussians.means, gaussians.quats, gaussians.scales, gaussians.opacities, gaussians.colors, cameras, background
    )


def _lrs(config: SplatsConfig) -> dict[str, float]:
    return {"means": config.lr_position[0], "log_scales": config.lr_scale, "quats": config.lr_rotation,
            "opacity_logits": config.lr_opacity, "colors": config.lr_color}


def _position_lr(config: SplatsConfig, fraction: float) -> float:
    start, end = config.lr_position
    return float(start * (end / start) ** min(max(fraction, 0.0), 1.0))


def _is_density_step(config: SplatsConfig, step: int) -> bool:
    every = max(1, int(round(config.densify_every_fraction * config.iterations)))
    lo = int(config.densify_from_to[0] * config.iterations)
    hi = int(config.densify_from_to[1] * config.iterations)
    return lo <= step <= hi and step > 0 and (step - lo) % every == 0


def optimise(
    gaussians: GaussianSet,
    guidance: Guidance,
    config: SplatsConfig,
    framing: Framing,
    seed: int,
    progress: Callable[[float, str], None] | None = None,
) -> TrainLog:
    """Optimise ``gaussians`` in place under ``guidance`` for ``config.iterations`` steps."""
    pools = training_cameras(config, framing, seed)
    for cameras in pools.values():
        guidance.prepare(cameras)
    rng = np.random.default_rng(seed + 104729)
    generator = torch.Generator().manual_seed(seed)
    optimizer = make_optimizer(gaussians, _lrs(config))
    stats = GradientStats.zeros(len(gaussians))
    reset_steps = {int(f * config.iterations) for f in config.opacity_reset_at}
    tan_half = math.tan(math.radians(config.fov_deg) / 2)
    log = TrainLog()
    started, cpu_started = time.perf_counter(), time.process_time()
    for step in range(config.iterations):
        fraction = step / config.iterations
        cameras = pools[resolution_at(config, fraction)]
        batch = cameras[rng.choice(len(cameras), size=config.views_per_step, replace=False).tolist()]
        out = render(gaussians, batch, guidance.background_rgb)
        result = guidance.loss(RenderedViews(batch, out["rgb"], out["alpha"], out["normal"], out["depth"]), fraction)
        optimizer.zero_grad()
        result.total.backward()
        guidance.after_backward()
        with torch.no_grad():
            depth = (gaussians.means[None] - batch.centers[:, None]).norm(dim=-1).mean(0)
            stats.add(gaussians.means.grad, depth, tan_half)
        optimizer.lrs["means"] = _position_lr(config, fraction)
        optimizer.step()
        with torch.no_grad():
            gaussians.colors.clamp_(0.0, 1.0)
        if _is_density_step(config, step):
            log.density_rounds.append(densify_and_prune(
                optimizer, gaussians, stats, config.densify_grad_threshold, config.min_opacity,
                2.0 * framing.radius_m, config.max_gaussians, generator,
            ))
            stats = GradientStats.zeros(len(gaussians))
        if step in reset_steps and step > 0:
            reset_opacity(optimizer, gaussians, config.opacity_reset_value)
        log.steps = step + 1
        log.final_terms = result.terms
        if progress is not None and (step % 10 == 0 or step == config.iterations - 1):
            progress((step + 1) / config.iterations, f"step {step + 1}/{config.iterations}")
    log.seconds = time.perf_counter() - started
    log.cpu_seconds = time.process_time() - cpu_started
    return log
