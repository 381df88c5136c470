"""THE sample transition of the coupled plants, shared by the TorchRL env, every evaluation
rollout and the gymnasium env: (t, X, u1) -> (t', X', reward, terminated, truncated, diverged).

Reward at the next sample r_k = −Σ q_i |e_i(k+1)|^p − q_u u1(k)² (paper eq. 20: p = 2, the
default; env.error_power). An episode is
truncated after `horizon` samples and terminated when the reward (bound_on=step, paper Sec. V
text) or the running return (bound_on=return, paper Algorithm 1) falls below `bound`, or when
the plant diverges: a non-finite or out-of-bound state, or a non-finite action. A diverged
copy's state is made finite (clamped at the bound) so nothing non-finite leaves the transition.
With `estimate` it also gives d_hat, the time-delay estimate of the lumped uncertainty over the
sample (the env.features entry d_hat, docs/training.md).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import torch
from torch import Tensor

from rlsmc.dynamics.plants.base import NormalFormPlant
from rlsmc.dynamics.reference import Reference
from rlsmc.sim.coupled import ORIGINAL, CoupledPlants

BOUND_ON = ("step", "return")


def step_reward(e: Tensor, u1: Tensor, q: Tensor, q_u: float, power: float = 2.0) -> Tensor:
    """r = −Σ q_i |e_i|^p − q_u u1² (paper eq. 20: p = 2); e [B, n], u1 [B] -> [B].

    p < 2 keeps the cost's slope at small errors: with p = 2 a held offset of 0.05 costs 0.0025
    a sample and its gradient vanishes at e = 0, with p = 1 it costs 0.05 (docs/training.md)."""
    return -(q * e.abs() ** power).sum(-1) - q_u * u1**2


@dataclasses.dataclass(frozen=True)
class EpisodeRules:
    """What a sample pays and what ends an episode (the `env` node's reward and limits)."""

    q: Tensor  # [n] weights of e_i²
    q_u: float | Tensor  # a float, or [B] per copy (a population's agents)
    horizon: int  # samples per episode (truncation)
    bound: float | None  # None: no early termination on the reward
    bound_on: str  # step | return
    divergence_bound: float
    error_power: float = 2.0  # p of q_i |e_i|^p (step_reward)

    @classmethod
    def make(
        cls,
        q: Sequence[float],
        q_u: float | Tensor,
        horizon: int,
        bound: float | None,
        bound_on: str,
        divergence_bound: float,
        dtype: torch.dtype,
        error_power: float = 2.0,
    ) -> EpisodeRules:
        return cls(
            torch.tensor(list(q), dtype=dtype),
            q_u.to(dtype) if isinstance(q_u, Tensor) else float(q_u),
            int(horizon),
            None if bound is None else float(bound),
            bound_on,
            float(divergence_bound),
            float(error_power),
        )


@dataclasses.dataclass
class Step:
    """One transition's outcome, each [B] (X [B, 2, n]); `ret` and `steps` are the running
    return and sample count of the episode including this sample."""

    t: Tensor
    X: Tensor
    z: Tensor | None
    reward: Tensor
    ret: Tensor
    steps: Tensor
    terminated: Tensor
    truncated: Tensor
    diverged: Tensor
    d_hat: Tensor | None = None  # [B], with `estimate` (zero on a diverged copy)


def transition(
    plants: CoupledPlants,
    rules: EpisodeRules,
    t: Tensor,
    X: Tensor,
    u1: Tensor,
    ret: Tensor,
    steps: Tensor,
    z: Tensor | None = None,
    stacked: NormalFormPlant | None = None,
    u1_charged: Tensor | None = None,
    reference: Reference | None = None,
    estimate: bool = False,
) -> Step:
    """One sample from (t [B], X [B, 2, n]) under the held u1 [B] (law state z; `stacked`: per-copy
    truth parameters, CoupledPlants.randomised / with_truths; `reference`: per-copy reference);
    ret [B] and steps [B] are the episode's so far. `u1_charged` is what q_u·u1² charges when it
    is not u1 itself (a model-based law's u − û). `estimate`: also d_hat (Step.d_hat)."""
    u1_finite = torch.nan_to_num(u1, nan=0.0, posinf=0.0, neginf=0.0)
    t_next, X_next, z_next = plants.advance(t, X, u1_finite, z, plants=stacked, reference=reference)
    lim = rules.divergence_bound
    bad_state = ~torch.isfinite(X_next).all(-1).all(-1) | (X_next.abs().amax((-2, -1)) > lim)
    diverged = bad_state | ~torch.isfinite(u1)
    X_next = torch.where(diverged[:, None, None], X_next.nan_to_num(lim, lim, -lim), X_next)
    X_next = X_next.clamp(-lim, lim)
    if z_next is not None:
        z_next = z_next.nan_to_num(lim, lim, -lim).clamp(-lim, lim)
    d_hat = None
    if estimate:
        # Time-delay estimate of Δf + Δg·u (paper eq. 1) averaged over the sample: what the
        # truth's x_n gained beyond the model's one-sample prediction from the same x under the
        # same input (CoupledPlants.predict), per second. A controller knows both: it measures
        # x_n and simulates the model.
        pred = plants.predict(t, X[..., ORIGINAL, :], u1_finite, reference)
        d_hat = (X_next[..., ORIGINAL, -1] - pred[..., -1]) / plants.ts
        d_hat = torch.where(diverged, 0.0, d_hat.nan_to_num(0.0, 0.0, 0.0)).clamp(-lim, lim)
    e = plants.error(X_next)
    # A diverged copy's action is penalised at most at the bound, so q_u·u1² stays finite.
    charged = u1_finite if u1_charged is None else u1_charged
    u1_cost = torch.where(diverged, charged.clamp(-lim, lim), charged)
    reward = step_reward(e, u1_cost, rules.q, rules.q_u, rules.error_power)
    ret = ret + reward
    steps = steps + 1
    terminated = diverged.clone()
    if rules.bound is not None:
        reading = reward if rules.bound_on == "step" else ret
        terminated |= reading < rules.bound
    truncated = (steps >= rules.horizon) & ~terminated
    return Step(t_next, X_next, z_next, reward, ret, steps, terminated, truncated, diverged, d_hat)
