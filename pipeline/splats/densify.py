"""Adaptive density control (3DGS): clone small Gaussians and split large ones where the view-space position
gradient is high, prune faint or oversized ones, and clamp opacities down on a schedule.

The optimiser's moment estimates follow the Gaussians: kept rows keep theirs, new rows start at zero.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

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


def _new_leaf(t: torch.Tensor) -> torch.Tensor:
    return t.detach().contiguous().requires_grad_(True)


def apply_to_optimizer(
    optimizer: torch.optim.Adam, gaussians: GaussianSet, keep: torch.Tensor, added: dict[str, torch.Tensor]
) -> None:
    """Keep rows ``keep`` (bool ``[N]``) of every parameter, append ``added`` rows, and carry Adam's state along."""
    new_tensors = {}
    for group in optimizer.param_groups:
        name = group["name"]
        old = group["params"][0]
        extra = added[name].to(old.dtype) if added else old.new_zeros((0,) + tuple(old.shape[1:]))
        fresh = _new_leaf(torch.cat([old.detach()[keep], extra]))
        state = optimizer.state.pop(old, None)
        if state:
            for key in ("exp_avg", "exp_avg_sq"):
                state[key] = torch.cat([state[key][keep], torch.zeros_like(extra)])
            optimizer.state[fresh] = state
        group["params"] = [fresh]
        new_tensors[name] = fresh
    gaussians.replace(new_tensors)


def densify_and_prune(
    optimizer: torch.optim.Adam,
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
        apply_to_optimizer(optimizer, gaussians, keep, added)
    return {"cloned": int(clone.sum()), "split": int(split.sum()), "pruned": int((~keep).sum() - split.sum())}


def reset_opacity(optimizer: torch.optim.Adam, gaussians: GaussianSet, ceiling: float) -> None:
    """Clamp every opacity to at most ``ceiling`` and clear its Adam moments (3DGS's opacity reset)."""
    with torch.no_grad():
        logit = float(torch.logit(torch.tensor(ceiling)))
        gaussians.opacity_logits.clamp_(max=logit)
        for group in optimizer.param_groups:
            if group["name"] == "opacity_logits":
                state = optimizer.state.get(group["params"][0])
                if state:
                    state["exp_avg"].zero_()
                    state["exp_avg_sq"].zero_()


def make_optimizer(gaussians: GaussianSet, lrs: dict[str, float]) -> torch.optim.Adam:
    """Adam with one named group per parameter (so density control can find and resize each)."""
    groups = []
    for name, tensor in gaussians.tensors().items():
        tensor.requires_grad_(True)
        groups.append({"params": [tensor], "lr": lrs[name], "name": name})
    return torch.optim.Adam(groups, lr=0.0, eps=1e-15)
