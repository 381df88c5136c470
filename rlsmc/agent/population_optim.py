"""Per-agent optimisation of a population's stacked parameters, each agent as if alone.

`FlatParams` re-points a stacked network's parameters (leading dim K, rlsmc/agent/ensemble.py)
at column blocks of one [K, P] tensor, so that Adam, gradient clipping and the soft target
update are a few elementwise ops on [K, P] with per-agent rows: a learning rate, τ and step
count per agent, and a mask [K] of the agents that move (the others keep parameters, moments
and step count exactly, like a single run's skipped or finished update).

Adam is torch.optim.Adam's own functional step on each moving agent's row (fused or not, as
optim.fused), clipping torch.nn.utils.clip_grad_norm_'s rule (one norm over the agent's whole
network, coefficient max_norm / (norm + 1e-6) clamped at 1) in a different rounding order
(tests/test_population.py: agent k against its single run).
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import Tensor, nn
from torch.optim.adam import adam


class FlatParams:
    """The parameters of `modules` as views of one [K, P] tensor `flat` (rows: agents).

    `rows` stacked networks per agent (TD3's critic copies, rlsmc/agent/population_td3.py):
    the parameters' leading dim is K·rows, agent k's networks are rows k·rows … k·rows + rows − 1,
    and agent k's row of `flat` holds all of them (one clipping norm, one Adam row)."""

    def __init__(self, modules: Sequence[nn.Module], rows: int = 1) -> None:
        self.params = [p for m in modules for p in m.parameters()]
        n_rows = self.params[0].shape[0]
        sizes = [p[0].numel() for p in self.params]
        ref = self.params[0]
        base = torch.empty(n_rows, sum(sizes), dtype=ref.dtype, device=ref.device)
        offset = 0
        for p, n in zip(self.params, sizes, strict=True):
            view = base[:, offset : offset + n].view_as(p)
            view.copy_(p.detach())
            p.data = view
            offset += n
        self.rows = int(rows)
        self.flat = base.view(n_rows // self.rows, -1)

    def grad(self) -> Tensor:
        """The gradients as one [K, P] tensor (zeros where a parameter got none)."""
        n_rows = self.flat.shape[0] * self.rows
        parts = [
            p.grad.reshape(n_rows, -1)
            if p.grad is not None
            else torch.zeros_like(p.reshape(n_rows, -1))
            for p in self.params
        ]
        return torch.cat(parts, dim=1).view(self.flat.shape)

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
    """torch.optim.Adam over FlatParams, one row per agent (lr [K]): each step runs torch's own
    functional Adam (`fused` as optim.fused) on the rows of the agents in the mask, each with
    its own learning rate and step count; the other rows are not touched."""

    def __init__(
        self,
        params: FlatParams,
        lr: Sequence[float],
        weight_decay: float = 0.0,
        fused: bool = False,
        betas: tuple[float, float] = (0.9, 0.999),
        eps: float = 1e-8,
    ) -> None:
        self.params, self.betas, self.eps = params, betas, eps
        self.weight_decay, self.fused = float(weight_decay), bool(fused)
        flat = params.flat
        self.lr = [float(v) for v in lr]
        self.exp_avg = torch.zeros_like(flat)
        self.exp_avg_sq = torch.zeros_like(flat)
        self.steps = [torch.tensor(0.0) for _ in self.lr]  # torch.optim.Adam's state "step"

    def step(self, grad: Tensor, mask: Sequence[bool]) -> None:
        """One Adam step of the agents in `mask` (K bools) from their rows of `grad` [K, P]."""
        (b1, b2), p = self.betas, self.params.flat
        for k in (k for k, on in enumerate(mask) if on):
            adam(
                [p[k]],
                [grad[k]],
                [self.exp_avg[k]],
                [self.exp_avg_sq[k]],
                [],
                [self.steps[k]],
                foreach=False,
                fused=self.fused,
                amsgrad=False,
                beta1=b1,
                beta2=b2,
                lr=self.lr[k],
                weight_decay=self.weight_decay,
                eps=self.eps,
                maximize=False,
            )

    def state_dict(self) -> dict:
        return {
            "exp_avg": self.exp_avg,
            "exp_avg_sq": self.exp_avg_sq,
            "steps": torch.stack(self.steps),
        }

    def load_state_dict(self, state: dict) -> None:
        for name in ("exp_avg", "exp_avg_sq"):
            getattr(self, name).copy_(state[name])
        self.steps = [s.clone() for s in state["steps"].unbind(0)]


def soft_update(target: FlatParams, source: FlatParams, tau: Tensor, mask: Tensor) -> None:
    """θ' ← θ' + τ_k(θ − θ') for the agents in `mask` (SoftUpdate's weight 1 − (1 − τ))."""
    weight = torch.where(mask, 1 - (1 - tau), torch.zeros_like(tau)).unsqueeze(1)
    target.flat.lerp_(source.flat, weight)
