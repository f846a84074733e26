"""Adam over the Gaussians' named parameter tensors, with rows that can be kept, dropped and appended.

Hand-written rather than ``torch.optim.Adam`` for two reasons: density control changes the number of rows of every
parameter (the moments must follow the rows, which torch's optimiser state is not built for), and importing
``torch.optim`` pulls in ``torch._dynamo``, seconds of start-up that the draft preset cannot spare.
"""

from __future__ import annotations

import torch


class RowAdam:
    """Adam (Kingma & Ba) with one learning rate per named tensor; tensors are ``[N, ...]`` with shared ``N``."""

    def __init__(self, params: dict[str, torch.Tensor], lrs: dict[str, float],
                 betas: tuple[float, float] = (0.9, 0.999), eps: float = 1e-15) -> None:
        self.params = params
        self.lrs = dict(lrs)
        self.betas = betas
        self.eps = eps
        self.steps = 0
        self.exp_avg = {name: torch.zeros_like(p) for name, p in params.items()}
        self.exp_avg_sq = {name: torch.zeros_like(p) for name, p in params.items()}
        for p in params.values():
            p.requires_grad_(True)

    def zero_grad(self) -> None:
        for p in self.params.values():
            p.grad = None

    @torch.no_grad()
    def step(self) -> None:
        self.steps += 1
        b1, b2 = self.betas
        bias1, bias2 = 1.0 - b1**self.steps, 1.0 - b2**self.steps
        for name, p in self.params.items():
            if p.grad is None:
                continue
            m, v = self.exp_avg[name], self.exp_avg_sq[name]
            m.mul_(b1).add_(p.grad, alpha=1.0 - b1)
            v.mul_(b2).addcmul_(p.grad, p.grad, value=1.0 - b2)
            denom = (v / bias2).sqrt_().add_(self.eps)
            p.addcdiv_(m, denom, value=-self.lrs[name] / bias1)

    @torch.no_grad()
    def resize(self, keep: torch.Tensor, added: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        """Keep rows ``keep`` (bool ``[N]``), append ``added[name]`` rows with zero moments; returns new leaves."""
        for name, p in list(self.params.items()):
            extra = added[name].to(p.dtype)
            fresh = torch.cat([p.detach()[keep], extra]).contiguous().requires_grad_(True)
            self.params[name] = fresh
            self.exp_avg[name] = torch.cat([self.exp_avg[name][keep], torch.zeros_like(extra)])
            self.exp_avg_sq[name] = torch.cat([self.exp_avg_sq[name][keep], torch.zeros_like(extra)])
        return dict(self.params)

    @torch.no_grad()
    def clear_moments(self, name: str) -> None:
        self.exp_avg[name].zero_()
        self.exp_avg_sq[name].zero_()
