"""Adaptive density control (3DGS): clone small Gaussians and split large ones where the view-space position
gradient is high, prune faint or oversized ones, and clamp opacities down on a schedule.

The optimiser's moment estimates follow the Gaussians: kept rows keep theirs, new rows start at zero.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from pipeline.splats.adam import RowAdam
from pipeline.splats.gaussians import PARAM_NAMES, GaussianSet


@dataclass
class GradientStats:
    """Running sum of each Gaussian's screen-space position gradient (NDC units) and how often it was seen."""

    total: torch.Tensor
    seen: torch.Tensor

    @classmethod
    def zeros(cls, n: int) -> "GradientStats":
        return cls(torch.zeros(n), torch.zeros(n))

    def add(self, means_grad: torch.Tensor, depth_m: torch.Tensor, tan_half_fov: float) -> None:
        """Fold in one step: ``|dL/dmean| * depth * tan(fov/2)`` is the gradient w.r.t. the NDC position."""
        norm = means_grad.norm(dim=-1)
        visible = norm > 0
        self.total += torch.where(visible, norm * depth_m * tan_half_fov, torch.zeros_like(norm))
        self.seen += visible.float()

    def mean(self) -> torch.Tensor:
        return self.total / self.seen.clamp_min(1.0)


def densify_and_prune(
    optimizer: RowAdam,
    gaussians: GaussianSet,
    stats: GradientStats,
    grad_threshold: float,
    min_opacity: float,
    extent_m: float,
    max_count: int,
    generator: torch.Generator,
) -> dict[str, int]:
    """One round of clone / split / prune; returns how many of each happened."""
    with torch.no_grad():
        grads = stats.mean()
        scales = gaussians.scales.detach()
        max_scale = scales.max(dim=-1).values
        room = max(max_count - len(gaussians), 0)
        hot = grads >= grad_threshold
        if int(hot.sum()) > room:  # grow only as far as the budget allows, hottest first
            limit = torch.topk(grads, room).values.min() if room > 0 else float("inf")
            hot = hot & (grads >= limit)
        small = max_scale <= 0.01 * extent_m
        clone, split = hot & small, hot & ~small
        tensors = {name: t.detach() for name, t in gaussians.tensors().items()}
        cloned = {name: t[clone] for name, t in tensors.items()}
        split_rows = {name: t[split].repeat_interleave(2, dim=0) for name, t in tensors.items()}
        if int(split.sum()):
            from pipeline.render.gaussian_project import quat_to_rotmat

            rot = quat_to_rotmat(split_rows["quats"])
            std = split_rows["log_scales"].exp()
            offset = torch.einsum("nij,nj->ni", rot, torch.randn(std.shape, generator=generator) * std)
            split_rows["means"] = split_rows["means"] + offset
            split_rows["log_scales"] = split_rows["log_scales"] - torch.log(torch.tensor(1.6))
        added = {name: torch.cat([cloned[name], split_rows[name]]) for name in PARAM_NAMES}
        faint = torch.sigmoid(tensors["opacity_logits"]) < min_opacity
        huge = max_scale > 0.1 * extent_m
        keep = ~(split | faint | huge)
        # Newly added rows are judged next round; prune only among the old ones.
        gaussians.replace(optimizer.resize(keep, added))
    return {"cloned": int(clone.sum()), "split": int(split.sum()), "pruned": int((~keep).sum() - split.sum())}


def reset_opacity(optimizer: RowAdam, gaussians: GaussianSet, ceiling: float) -> None:
    """Clamp every opacity to at most ``ceiling`` and clear its Adam moments (3DGS's opacity reset)."""
    with torch.no_grad():
        gaussians.opacity_logits.clamp_(max=float(torch.logit(torch.tensor(ceiling))))
    optimizer.clear_moments("opacity_logits")


def make_optimizer(gaussians: GaussianSet, lrs: dict[str, float]) -> RowAdam:
    """Adam with one learning rate per parameter tensor, resizable by density control."""
    return RowAdam(gaussians.tensors(), lrs)
