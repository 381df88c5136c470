"""What a policy observes of the coupled plants: the error e = x − x̂ (paper eq. 19), optionally
with x, x̂, x̂ one sample ahead, the reference (y and its derivatives), t and u_hat, in the order
given by `features`.

x_hat_next is x̂(t + ts), the simplified closed loop advanced one sample (CoupledPlants.preview):
the desired state at the next sample, which a correction held over the sample has to steer the
plant to (docs/training.md, what a held correction can reach). A deployed controller simulates
x̂ anyway; the feature is its one-sample preview, not information about the true plant.

d_hat is the time-delay estimate of the lumped uncertainty Δf + Δg·u (paper eq. 1) over the last
sample: (x_n(t) − the model's prediction of it from x(t − ts) under the applied input) / ts
(rlsmc/sim/transition.py; zero at an episode's start). Through it the policy sees the plant it
meets, not only the one it was trained on: the correction that cancels it, −d_hat / g, is what
time-delay control applies (docs/training.md). It is a feature with memory: the env, the
rollouts and the gym env carry it from sample to sample. It reads the true x, so it needs
uncertainty.noise_std = 0 (rlsmc/sim/physics.py says so).

u_hat is the nominal law û(t, x) at the measured x (paper eq. 6-7): no information beyond x, t
and the reference, but the correction the plant needs is nearly affine in it (for the paper's
plant u1* = (m/m̂ − 1)·û + terms in x: docs/training.md), which an MLP would otherwise have to
rebuild, switching term sign(σ̂) included. A deployed controller computes û anyway."""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import Tensor

from rlsmc.dynamics.reference import Reference
from rlsmc.dynamics.uncertainty import Groups
from rlsmc.sim.coupled import ORIGINAL, SIMPLIFIED, CoupledPlants

FEATURES = ("e", "x", "x_hat", "x_hat_next", "ref", "t", "u_hat", "d_hat")


def observation_layout(features: Sequence[str], order: int) -> list[str]:
    """Names of the observation's columns, in order."""
    names: list[str] = []
    for feat in features:
        if feat in ("t", "u_hat", "d_hat"):
            names.append(feat)
        elif feat == "ref":
            names += ["ref"] + [f"ref_d{k}" for k in range(1, order + 1)]
        else:
            names += [f"{feat}{i}" for i in range(1, order + 1)]
    return names


def observe(
    plants: CoupledPlants,
    features: Sequence[str],
    t: Tensor,
    X: Tensor,
    generator: torch.Generator | Groups | None = None,
    reference: Reference | None = None,
    d_hat: Tensor | None = None,
) -> Tensor:
    """The observation for state (t [B], X [B, 2, n]) as a float32 tensor [B, obs_dim].

    e and x come from the measured x (uncertainty.noise_std, noise drawn from `generator`, or
    per group of rows from its own: Uncertainty.measure);
    x̂, its preview, the reference (`reference` per copy, else the designed one) and t are
    exact; d_hat [B] is the transition's (Step.d_hat), None: zero (an episode's first sample)."""
    x = plants.uncertainty.measure(X[..., ORIGINAL, :], generator)
    parts = []
    for feat in features:
        if feat == "e":
            parts.append(x - X[..., SIMPLIFIED, :])
        elif feat == "x":
            parts.append(x)
        elif feat == "x_hat":
            parts.append(X[..., SIMPLIFIED, :])
        elif feat == "x_hat_next":
            parts.append(plants.preview(t, X, reference))
        elif feat == "ref":
            parts.append(plants.reference_of(reference).derivatives(t, plants.order))
        elif feat == "t":
            parts.append(t.unsqueeze(-1))
        elif feat == "u_hat":
            parts.append(plants.smc.control(t, x, reference).unsqueeze(-1))
        elif feat == "d_hat":
            parts.append((t.new_zeros(t.shape) if d_hat is None else d_hat).unsqueeze(-1))
    return torch.cat(parts, dim=-1).to(torch.float32)
