"""The d_hat feature, the time-delay estimate of the lumped uncertainty (rlsmc/sim/transition.py),
against what it must be, and carried alike by the TorchRL env, the evaluation rollout and the gym
env.

The analytic case: truth = model with f = 0 and g = 1/m, the disturbance d(t) on the input the
only uncertainty, and a vanishing reaching rate. Under the nominal law both the truth and the
model's prediction obey x2' = y'' − λ(x2 − y') (+ g·d on the truth) with λ = a1/a2, the laws held
over each of the N substeps of h, so the difference δ = x2 − x2_pred grows by
δ_{j+1} = (1 − λh)·δ_j + h·g·d(t_j) from δ_0 = 0, and d_hat = δ_N / ts."""

from __future__ import annotations

import math

import pytest
import torch

from rlsmc.evaluation.rollout import rollout
from rlsmc.sim.observation import observation_layout
from rlsmc.sim.physics import make_loop, make_physics
from rlsmc.training.env import make_env

from .conftest import compose_config

FEATURES = ["e", "x", "ref", "t", "d_hat"]
ANALYTIC = [
    "+exp=paper",
    f"env.features=[{','.join(FEATURES)}]",
    "plant.mismatch=0",
    "plant.model.m=0.5",
    "plant.model.c_lin=0",
    "plant.model.k=0",
    "smc.mu=1e-12",
    "smc.surface=[2.0,1.0]",
    "uncertainty=disturbance",
]


def _loop(overrides):
    cfg = compose_config("train", overrides)
    return cfg, make_loop(cfg, make_physics(cfg), compile=False)


def _policy(obs: torch.Tensor) -> torch.Tensor:
    """A correction that changes every sample and reads the observation."""
    return 0.7 * torch.sin(3.0 * obs[:, 0] + obs[:, -2]) - 0.2 * obs[:, 1]


D_HAT = observation_layout(FEATURES, 2).index("d_hat")


def _observations(loop, x0, horizon, q=(1.0, 1.0), q_u=0.0) -> torch.Tensor:
    """What `_policy` observes along the rollout from x0 (x̂0 = x0): [B, horizon + 1, obs]."""
    seen = []

    def policy(obs):
        seen.append(obs)
        return _policy(obs)

    rollout(loop, policy, x0, x0.clone(), horizon, FEATURES, list(q), q_u)
    return torch.stack(seen, dim=1)


def test_d_hat_is_the_analytic_estimate_of_a_matched_disturbance():
    cfg, loop = _loop(ANALYTIC)
    unc = cfg.uncertainty.disturbance
    g, lam, ts, N = 2.0, 2.0, loop.ts, loop.substeps
    h = ts / N
    x0 = torch.tensor([[0.3, -0.2], [1.5, 0.4]], dtype=torch.float64)
    got = _observations(loop, x0, 12)[
        ..., D_HAT
    ].double()  # [B, 13]: sample k's covers t_{k-1}..t_k
    assert torch.equal(got[:, 0], torch.zeros(2))  # nothing to estimate at the start
    for k in range(1, 13):
        delta = 0.0
        for j in range(N):
            tj = (k - 1) * ts + j * h
            d = unc.constant + unc.amplitude * math.sin(unc.omega * tj)
            delta = (1 - lam * h) * delta + h * g * d
        want = torch.full((2,), delta / ts, dtype=torch.float64)
        torch.testing.assert_close(got[:, k], want, rtol=2e-7, atol=1e-9)  # float32 observation


def test_d_hat_is_zero_when_the_truth_is_the_model():
    _, loop = _loop(["+exp=paper", f"env.features=[{','.join(FEATURES)}]", "plant.mismatch=0"])
    x0 = torch.tensor([[0.0, 0.0], [2.0, -1.0], [-1.0, 1.5]], dtype=torch.float64)
    assert _observations(loop, x0, 20)[..., D_HAT].abs().max() <= 1e-9


def test_the_env_and_the_rollout_carry_the_same_d_hat():
    """The TorchRL env's observations along an episode equal the evaluation rollout's under the
    same policy from the same start (the paper's truth: d_hat far from zero)."""
    overrides = ["+exp=paper", f"env.features=[{','.join(FEATURES)}]", "env.batch_size=1"]
    cfg, loop = _loop(overrides)
    env = make_env(cfg.env, loop)
    td = env.reset()
    from_env = [td["observation"]]
    for _ in range(10):
        td["action"] = _policy(td["observation"]).unsqueeze(-1)
        td = env.step(td)["next"]
        from_env.append(td["observation"])
    from_env = torch.cat(from_env)
    x0 = torch.tensor([list(cfg.env.x0)], dtype=torch.float64)
    from_rollout = _observations(loop, x0, 10, cfg.env.q, float(cfg.env.q_u))[0]
    torch.testing.assert_close(from_env, from_rollout, rtol=0, atol=0)
    assert from_env[1:, D_HAT].abs().min() > 0.01


def test_the_gym_env_carries_the_same_d_hat():
    pytest.importorskip("gymnasium")
    from rlsmc.training.gym_env import PlantGym

    cfg, loop = _loop(["+exp=paper", f"env.features=[{','.join(FEATURES)}]"])
    gym_env = PlantGym(loop, cfg.env)
    obs, _ = gym_env.reset(seed=0)
    from_gym = [torch.from_numpy(obs)]
    for _ in range(10):
        u1 = _policy(from_gym[-1][None]).numpy()
        obs, *_ = gym_env.step(u1)
        from_gym.append(torch.from_numpy(obs))
    x0 = torch.tensor([list(cfg.env.x0)], dtype=torch.float64)
    from_rollout = _observations(loop, x0, 10, cfg.env.q, float(cfg.env.q_u))[0]
    torch.testing.assert_close(torch.stack(from_gym), from_rollout, rtol=0, atol=0)
