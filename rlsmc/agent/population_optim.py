"""Per-agent optimisation of a population's stacked parameters, each agent as if alone.

`FlatParams` re-points a stacked network's parameters (leading dim K, rlsmc/agent/ensemble.py)
at column blocks of one [K, P] tensor, so that Adam, gradient clipping and the soft target
update are a few elementwise ops on [K, P] with per-agent rows: a learning rate, τ and step
count per agent, and a mask [K] of the agents that move (the others keep parameters, moments
and step count exactly, like a single run's skipped or finished update).

The update rule is torch.optim.Adam's (L2 weight decay, bias corrections from the agent's own
step count) and torch.nn.utils.clip_grad_norm_'s (one norm over the agent's whole network,
coefficient max_norm / (norm + 1e-6) clamped at 1); the rounding order differs from the fused
kernel in the last bits (tests/test_population.py: agent k against its single run).
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import Tensor, nn


class FlatParams:
    """The parameters of `modules` as views of one [K, P] tensor `flat` (rows: agents)."""

    def __init__(self, modules: Sequence[nn.Module]) -> None:
        self.params = [p for m in modules for p in m.parameters()]
        K = self.params[0].shape[0]
        sizes = [p[0].numel() for p in self.params]
        ref = self.params[0]
        self.flat = torch.empty(K, sum(sizes), dtype=ref.dtype, device=ref.device)
        offset = 0
        for p, n in zip(self.params, sizes, strict=True):
            view = self.flat[:, offset : offset + n].view_as(p)
            view.copy_(p.detach())
            p.data = view
            offset += n

    def grad(self) -> Tensor:
        """The gradients as one [K, P] tensor (zeros where a parameter got none)."""
        K = self.flat.shape[0]
        parts = [
            p.grad.reshape(K, -1) if p.grad is not None else torch.zeros_like(p.reshape(K, -1))
            for p in self.params
        ]
        return torch.cat(parts, dim=1)

    def zero_grad(self) -> None:
        for p in self.params:
            p.grad = None


def clip_per_agent(grad: Tensor, max_norm: float | None) -> Tensor:
    """clip_grad_norm_ of each agent's row of `grad` [K, P] (None: unchanged)."""
    if max_norm is None:
        return grad
    norm = torch.linalg.vector_norm(grad, 2, dim=1, keepdim=True)
    return grad * (max_norm / (norm + 1e-6)).clamp(max=1.0)


class PopulationAdam:
    """torch.optim.Adam over FlatParams, one row per agent (lr [K]), masked per step."""

    def __init__(
        self,
        params: FlatParams,
        lr: Sequence[float],
        weight_decay: float = 0.0,
        betas: tuple[float, float] = (0.9, 0.999),
        eps: float = 1e-8,
    ) -> None:
        self.params, self.betas, self.eps = params, betas, eps
        self.weight_decay = float(weight_decay)
        flat = params.flat
        self.lr = torch.tensor(list(lr), dtype=torch.float64, device=flat.device)
        self.exp_avg = torch.zeros_like(flat)
        self.exp_avg_sq = torch.zeros_like(flat)
        self.steps = torch.zeros(flat.shape[0], dtype=torch.float64, device=flat.device)

    def step(self, grad: Tensor, mask: Tensor) -> None:
        """One Adam step of the agents in `mask` [K] bool from their rows of `grad` [K, P]."""
        (b1, b2), p = self.betas, self.params.flat
        if self.weight_decay:
            grad = grad.add(p, alpha=self.weight_decay)
        steps = self.steps + mask.to(self.steps.dtype)
        exp_avg = self.exp_avg.lerp(grad, 1 - b1)
        exp_avg_sq = self.exp_avg_sq.mul(b2).addcmul_(grad, grad, value=1 - b2)
        step_size = (self.lr / (1 - b1**steps)).to(p.dtype).unsqueeze(1)
        bc2_sqrt = (1 - b2**steps).sqrt().to(p.dtype).unsqueeze(1)
        denom = (exp_avg_sq.sqrt() / bc2_sqrt).add_(self.eps)
        new = p - step_size * exp_avg / denom
        keep = mask.unsqueeze(1)
        self.exp_avg.copy_(torch.where(keep, exp_avg, self.exp_avg))
        self.exp_avg_sq.copy_(torch.where(keep, exp_avg_sq, self.exp_avg_sq))
        p.copy_(torch.where(keep, new, p))
        self.steps = steps

    def state_dict(self) -> dict[str, Tensor]:
        return {"exp_avg": self.exp_avg, "exp_avg_sq": self.exp_avg_sq, "steps": self.steps}

    def load_state_dict(self, state: dict[str, Tensor]) -> None:
        for name in ("exp_avg", "exp_avg_sq"):
            getattr(self, name).copy_(state[name])
        self.steps = state["steps"].to(self.steps)


def soft_update(target: FlatParams, source: FlatParams, tau: Tensor, mask: Tensor) -> None:
    """θ' ← θ' + τ_k(θ − θ') for the agents in `mask` (SoftUpdate's weight 1 − (1 − τ))."""
    weight = torch.where(mask, 1 - (1 - tau), torch.zeros_like(tau)).unsqueeze(1)
    target.flat.lerp_(source.flat, weight)
