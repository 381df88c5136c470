"""Deterministic rollouts of any controller on the coupled plants, with trajectory and metrics.

A controller is the law on the original plant (rlsmc/control/laws.py: `nominal` û(t, x) + u1, or a
model-based baseline) together with a policy giving u1 from the observation once per sample
(zero for the model-based ones). A law's own state (super-twisting's v) is carried through.
"""

from __future__ import annotations

import csv
import dataclasses
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path

import numpy as np
import torch
from torch import Tensor

from rlsmc.config.schema import EvalConfig
from rlsmc.dynamics.plants.base import NormalFormPlant
from rlsmc.dynamics.reference import Reference
from rlsmc.evaluation.metrics import full_metrics
from rlsmc.runtime.io import atomic_open, write_json
from rlsmc.runtime.validate import check_node
from rlsmc.sim.coupled import ORIGINAL, SIMPLIFIED, CoupledPlants
from rlsmc.sim.observation import observe
from rlsmc.sim.transition import EpisodeRules, transition

Policy = Callable[[Tensor], Tensor]  # observation [B, obs_dim] -> u1 [B]


def zero_policy(obs: Tensor) -> Tensor:
    return obs.new_zeros(obs.shape[0])


@dataclasses.dataclass
class Controller:
    """The law on the original plant (rlsmc.control.LAWS) and the policy giving u1 (zero for the
    model-based laws)."""

    name: str
    law: str
    policy: Policy


@dataclasses.dataclass(frozen=True)
class Tolerances:
    """The thresholds of the settling and reaching times (docs/metrics.md)."""

    settle_delta: float  # δ: settling time = first t after which |e1| (|x1 − y|) stays <= δ
    reach_band: float  # reaching time of σ = first t with |σ| <= reach_band


def make_tolerances(cfg) -> Tolerances:
    """From the `eval` node."""
    check_node(cfg, EvalConfig, "eval")
    return Tolerances(float(cfg.settle_delta), float(cfg.reach_band))


@torch.no_grad()
def rollout(
    plants: CoupledPlants,
    policy: Policy,
    x0: Tensor,
    xhat0: Tensor,
    horizon: int,
    features: Sequence[str],
    q: Sequence[float],
    q_u: float | Tensor,
    divergence_bound: float = 1e3,
    stacked: NormalFormPlant | None = None,
    reference: Reference | None = None,
    noise_groups: Sequence[int] | None = None,
    error_power: float = 2.0,
) -> dict[str, Tensor]:
    """Roll B = x0.shape[0] copies for `horizon` samples; every entry is [B, N+1, ...].

    Row k holds the state at t_k and the controls applied from t_k (at its first substep);
    row N holds the controls that would be applied next. `reward` is [B, N]. Each sample is
    THE transition (rlsmc/sim/transition.py) without the reward bound: a copy that diverges is
    held at its (finite, clamped) state from then on and `diverged` [B, N+1] says since when.
    `stacked` (per-copy truths, CoupledPlants.with_truths) and `reference` (per-copy reference)
    make every copy its own case (rlsmc/evaluation/suite_eval.py); None: the configured ones.
    `q_u` may be [B], per copy (a population's agents: rlsmc/training/population_eval.py).
    `noise_groups`: consecutive row counts (summing to B) that draw their measurement noise
    each from its own generator seeded 0, as each would in a rollout of its own.
    `error_power`: p of the reward's q_i |e_i|^p (env.error_power).
    """
    X = torch.stack([x0, xhat0], dim=-2).to(plants.dtype)
    B = X.shape[0]
    t = torch.zeros(B, dtype=plants.dtype)
    rules = EpisodeRules.make(
        q, q_u, horizon, None, "step", divergence_bound, plants.dtype, error_power
    )
    ret = torch.zeros(B, dtype=plants.dtype)
    steps = torch.zeros(B, dtype=torch.int64)
    dead = torch.zeros(B, dtype=torch.bool)
    rows: dict[str, list[Tensor]] = {
        k: []
        for k in (
            "t",
            "x",
            "x_hat",
            "ref",
            "e",
            "sigma",
            "sigma_hat",
            "u_hat",
            "u1",
            "u",
            "diverged",
        )
    }
    rewards = []
    z = plants.initial_law_state(B)
    # Measurement noise (uncertainty.noise_std): the same seeded sequence for every rollout.
    noise = None
    if plants.uncertainty.noise_std:
        noise = torch.Generator().manual_seed(0)
        if noise_groups is not None:
            noise = [(int(n), torch.Generator().manual_seed(0)) for n in noise_groups]
    estimate, d_hat = "d_hat" in features, None  # carried from sample to sample
    for k in range(horizon + 1):
        obs = observe(plants, features, t, X, noise, reference, d_hat)
        u1 = policy(obs).reshape(-1).to(plants.dtype)
        u1 = torch.where(dead, torch.zeros_like(u1), u1)
        c = plants.controls(t, X, u1.nan_to_num(0.0, 0.0, 0.0), z, stacked, reference)
        for name, value in (
            ("t", t),
            ("x", X[..., ORIGINAL, :]),
            ("x_hat", X[..., SIMPLIFIED, :]),
            ("ref", plants.reference_of(reference)(t)),
            ("e", plants.error(X)),
            ("sigma", plants.sigma(X)),
            ("sigma_hat", plants.sigma_hat(t, X, reference)),
            ("u_hat", c.u_hat),
            ("u1", c.u1),
            ("u", c.u),
            ("diverged", dead),
        ):
            rows[name].append(value)
        if k < horizon:
            # The reward charges the correction applied from t_k, u − û(t_k, x): u1 under the
            # nominal law, the deviation from it under a model-based baseline.
            s = transition(
                plants,
                rules,
                t,
                X,
                u1,
                ret,
                steps,
                z,
                stacked,
                c.u1,
                reference=reference,
                estimate=estimate,
            )
            if estimate:
                d_hat = s.d_hat if d_hat is None else torch.where(dead, d_hat, s.d_hat)
            X = torch.where(dead[:, None, None], X, s.X)
            z = s.z if z is None else torch.where(dead.reshape(-1, *[1] * (z.dim() - 1)), z, s.z)
            t, ret, steps = s.t, s.ret, s.steps
            rewards.append(torch.where(dead, torch.zeros_like(s.reward), s.reward))
            dead = dead | s.diverged
    out = {k: torch.stack(v, dim=1) for k, v in rows.items()}
    out["reward"] = torch.stack(rewards, dim=1) if rewards else X.new_zeros(X.shape[0], 0)
    return out


def trajectory_metrics(traj: dict[str, Tensor], ts: float, tol: Tolerances, index: int = 0) -> dict:
    """full_metrics of copy `index` of a rollout."""
    get = {k: v[index].numpy() for k, v in traj.items()}
    return full_metrics(
        t=get["t"],
        e=get["e"],
        track=get["x"][:, 0] - get["ref"],
        u=get["u"],
        reward=get["reward"],
        ts=ts,
        sigma=get["sigma"],
        settle_delta=tol.settle_delta,
        reach_band=tol.reach_band,
    )


def write_trajectory(path: str | Path, traj: dict[str, Tensor], index: int = 0) -> None:
    """trajectory.csv: t, x1..xn, xhat1..xhatn, ref, e1..en, sigma, sigma_hat, u_hat, u1, u."""
    n = traj["x"].shape[-1]
    header = (
        ["t"]
        + [f"x{i}" for i in range(1, n + 1)]
        + [f"xhat{i}" for i in range(1, n + 1)]
        + ["ref"]
        + [f"e{i}" for i in range(1, n + 1)]
        + ["sigma", "sigma_hat", "u_hat", "u1", "u"]
    )
    cols = [
        traj["t"][index, :, None],
        traj["x"][index],
        traj["x_hat"][index],
        traj["ref"][index, :, None],
        traj["e"][index],
    ]
    cols += [traj[k][index, :, None] for k in ("sigma", "sigma_hat", "u_hat", "u1", "u")]
    table = torch.cat(cols, dim=-1).numpy()
    with atomic_open(path) as fh:
        writer = csv.writer(fh)
        writer.writerow(header)
        writer.writerows([[repr(float(v)) for v in row] for row in table])


def evaluate_start(
    plants: CoupledPlants,
    policy: Policy,
    env_cfg,
    x0: Sequence[float],
    xhat0: Sequence[float] | None,
    horizon: int,
    tol: Tolerances,
) -> tuple[dict[str, Tensor], dict]:
    """One deterministic rollout from (x0, x̂0) and its metrics, with what simulated it."""
    traj = rollout_starts(plants, policy, {"x0": x0}, xhat0, horizon, env_cfg)["x0"]
    return traj, start_metrics(plants, traj, tol)


def rollout_starts(
    plants: CoupledPlants,
    policy: Policy,
    starts: Mapping[str, Sequence[float]],
    xhat0: Sequence[float] | None,
    horizon: int,
    env_cfg,
) -> dict[str, dict[str, Tensor]]:
    """One batched rollout over all named starts (x̂0 = x0 unless given); per-start
    single-copy trajectories."""
    x0 = torch.tensor([list(map(float, v)) for v in starts.values()], dtype=plants.dtype)
    traj = rollout_batch(plants, policy, x0, xhat0, horizon, env_cfg)
    return dict(zip(starts, split_rows(traj, [1] * len(starts)), strict=True))


def split_rows(traj: dict[str, Tensor], sizes: Sequence[int]) -> list[dict[str, Tensor]]:
    """A batched rollout's copies cut into consecutive parts of `sizes` rows (summing to B)."""
    out, start = [], 0
    for n in sizes:
        out.append({k: v[start : start + n] for k, v in traj.items()})
        start += n
    return out


def rollout_batch(
    plants: CoupledPlants,
    policy: Policy,
    x0: Tensor,
    xhat0: Sequence[float] | None,
    horizon: int,
    env_cfg,
    stacked: NormalFormPlant | None = None,
) -> dict[str, Tensor]:
    """rollout from the starts x0 [B, n] (x̂0 = x0 unless given) with the env config's
    features and reward weights; `stacked` as in `rollout` (per-copy truths)."""
    xh = x0 if xhat0 is None else torch.tensor([list(map(float, xhat0))] * len(x0))
    return rollout(
        plants,
        policy,
        x0,
        xh.to(plants.dtype),
        horizon,
        env_cfg.features,
        env_cfg.q,
        float(env_cfg.q_u),
        float(env_cfg.divergence_bound),
        stacked=stacked,
        error_power=float(env_cfg.error_power),
    )


def start_metrics(plants: CoupledPlants, traj: dict[str, Tensor], tol: Tolerances) -> dict:
    """trajectory_metrics of a single-copy rollout, with what simulated it."""
    metrics = trajectory_metrics(traj, plants.ts, tol)
    metrics.update(
        ts=plants.ts,
        substeps=plants.substeps,
        integrator=plants.integrator,
        x0=traj["x"][0, 0].tolist(),
        xhat0=traj["x_hat"][0, 0].tolist(),
        horizon=traj["reward"].shape[1],
        law=plants.law,
        diverged=bool(traj["diverged"][0, -1]),
    )
    return metrics


def write_evaluation(folder: str | Path, traj: dict[str, Tensor], metrics: dict) -> None:
    folder = Path(folder)
    write_trajectory(folder / "trajectory.csv", traj)
    write_json(folder / "metrics.json", metrics)


def as_numpy(traj: dict[str, Tensor]) -> dict[str, np.ndarray]:
    return {k: v.numpy() for k, v in traj.items()}
