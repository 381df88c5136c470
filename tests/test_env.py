"""The batched TorchRL env: specs, reward, truncation, the two termination readings, partial
resets, initial-state boxes and divergence handling."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
from hydra import compose, initialize_config_dir
from tensordict import TensorDict
from torchrl.envs.utils import check_env_specs

from rlsmc.runtime.errors import ConfigError
from rlsmc.runtime.hparams import flat_config
from rlsmc.sim.physics import make_loop, make_physics
from rlsmc.training.checkpoint import check_resumable
from rlsmc.training.env import CoupledPlantEnv, make_env

from .conftest import compose_config

CONF = Path(__file__).resolve().parents[1] / "conf"


def build(*overrides: str) -> CoupledPlantEnv:
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = compose("train", overrides=["+exp=paper", *overrides])
    return make_env(cfg.env, make_loop(cfg, make_physics(cfg)))


def zeros_policy(td):
    return td.set("action", torch.zeros(*td.batch_size, 1))


def all_finite(td: TensorDict) -> bool:
    return all(
        torch.isfinite(v).all().item()
        for v in td.values(include_nested=True, leaves_only=True)
        if v.is_floating_point()
    )


@pytest.mark.parametrize(
    "overrides",
    [
        "",
        "env.batch_size=4 env.features=[e,x,x_hat,ref,t,u_hat]"
        " env.x0_low=[-1,-1] env.x0_high=[1,1]",
        "plant=chain3 smc.surface=[1,2,1] env.q=[1,1,1] env.x0=[0,0,0] env.batch_size=3",
    ],
    ids=["paper", "batched_all_features", "chain3"],
)
def test_check_env_specs(overrides):
    env = build(*overrides.split())
    check_env_specs(env)


def test_reward_is_minus_weighted_squared_error_at_the_next_sample():
    box = ("env.x0_low=[-2,-2]", "env.x0_high=[2,2]")
    env = build("env.batch_size=3", "env.q=[2.0,0.5]", "env.q_u=0.3", "env.xhat0=[0,0]", *box)
    td = env.reset()
    action = torch.tensor([[0.7], [-1.5], [0.0]])
    nxt = env.step(td.set("action", action))["next"]
    X = nxt["state"]
    e = X[:, 0, :] - X[:, 1, :]
    by_hand = -(2.0 * e[:, 0] ** 2 + 0.5 * e[:, 1] ** 2) - 0.3 * action[:, 0].double() ** 2
    assert torch.allclose(nxt["reward"][:, 0].double(), by_hand, rtol=1e-6, atol=1e-9)
    assert torch.allclose(nxt["episode_return"], nxt["reward"])
    assert torch.equal(nxt["observation"], e.float())  # features = [e]
    assert torch.allclose(nxt["time"], torch.full((3, 1), 0.1, dtype=torch.float64))
    assert torch.equal(nxt["step_count"], torch.ones(3, 1, dtype=torch.int64))


@pytest.mark.parametrize("power", [1.0, 0.5])
def test_reward_with_an_error_power_is_minus_weighted_abs_error_to_that_power(power):
    box = ("env.x0_low=[-2,-2]", "env.x0_high=[2,2]")
    env = build(
        "env.batch_size=3", "env.q=[2.0,0.5]", "env.q_u=0.3", f"env.error_power={power}", *box
    )
    td = env.reset()
    action = torch.tensor([[0.7], [-1.5], [0.0]])
    nxt = env.step(td.set("action", action))["next"]
    X = nxt["state"]
    e = (X[:, 0, :] - X[:, 1, :]).abs()
    by_hand = -(2.0 * e[:, 0] ** power + 0.5 * e[:, 1] ** power) - 0.3 * action[:, 0].double() ** 2
    assert torch.allclose(nxt["reward"][:, 0].double(), by_hand, rtol=1e-6, atol=1e-9)


def test_evaluation_returns_charge_the_env_error_power():
    """A rollout's reward (the `return` metric) is the env's: error_power reaches it."""
    from rlsmc.evaluation.rollout import rollout_batch

    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = compose("train", overrides=["+exp=paper", "env.error_power=1.0", "env.q=[1.0,0.1]"])
    loop = make_loop(cfg, make_physics(cfg))
    x0 = torch.tensor([[1.0, -0.5], [0.0, 0.0]], dtype=torch.float64)
    traj = rollout_batch(loop, lambda obs: torch.full((obs.shape[0],), 0.5), x0, None, 5, cfg.env)
    e = (traj["x"] - traj["x_hat"])[:, 1:, :].abs()
    by_hand = -(e[..., 0] + 0.1 * e[..., 1])
    assert torch.allclose(traj["reward"].double(), by_hand, rtol=1e-9, atol=1e-12)


def test_a_checkpoint_from_before_error_power_resumes_only_at_the_paper_reward():
    cfg = compose_config("train", ["+exp=smoke"])
    other = compose_config("train", ["+exp=smoke", "env.error_power=1.0"])
    saved = {k: v for k, v in flat_config(cfg).items() if k != "env.error_power"}
    check_resumable(saved, cfg)  # at 2, the reward every run had before the key
    with pytest.raises(ConfigError, match=r"env\.error_power=1\.0: not in the checkpoint"):
        check_resumable(saved, other)


def test_truncation_after_horizon_samples():
    env = build("env.horizon=5", "env.bound=null", "env.batch_size=2")
    r = env.rollout(20, policy=zeros_policy)
    assert r.shape == (2, 5)
    truncated = r["next", "truncated"][..., 0]
    assert truncated[:, :4].sum().item() == 0 and truncated[:, 4].all()
    assert not r["next", "terminated"].any()
    assert torch.equal(r["next", "done"], r["next", "truncated"])
    assert torch.equal(r["next", "step_count"][0, :, 0], torch.arange(1, 6))


def test_bound_on_step_and_on_return_differ():
    """Nominal only (u1 = 0) on the paper's plant: every reward stays above −20 but the running
    return sinks below it, so bound_on=step never fires and bound_on=return fires where Σr < −20."""
    free = build("env.bound=null").rollout(70, policy=zeros_policy)
    rewards = free["next", "reward"][0, :, 0].double()
    returns = rewards.cumsum(0)
    bound = -20.0
    assert rewards.min().item() > bound  # no single step is that bad
    k_return = int((returns < bound).nonzero()[0])  # first sample where the return falls below
    assert 0 < k_return < 69
    assert returns[k_return - 1] > bound + 0.1 and returns[k_return] < bound - 0.1  # no tie

    per_step = build(f"env.bound={bound}", "env.bound_on=step").rollout(70, policy=zeros_policy)
    assert per_step.shape[-1] == 70 and not per_step["next", "terminated"].any()
    assert per_step["next", "truncated"][0, -1].item()

    on_return = build(f"env.bound={bound}", "env.bound_on=return")
    r = on_return.rollout(70, policy=zeros_policy)
    assert r.shape[-1] == k_return + 1
    assert r["next", "terminated"][0, -1].item() and not r["next", "terminated"][0, :-1].any()
    assert not r["next", "truncated"].any() and not r["next", "diverged"].any()

    # and a bound that a single step does cross: bound_on=step fires at the first such step
    step_bound = rewards.min().item() / 2
    k_step = int((rewards < step_bound).nonzero()[0])
    r = build(f"env.bound={step_bound}", "env.bound_on=step").rollout(70, policy=zeros_policy)
    assert r.shape[-1] == k_step + 1 and r["next", "terminated"][0, -1].item()


def test_masked_partial_reset():
    env = build("env.batch_size=4", "env.x0_low=[-1,-1]", "env.x0_high=[1,1]")
    td = env.reset()
    for _ in range(3):
        td = env.step(td.set("action", torch.ones(4, 1)))["next"].clone()
    before = td.clone()
    mask = torch.tensor([True, False, True, False])
    out = env.reset(td.set("_reset", mask.unsqueeze(-1)))
    for key in ("state", "time", "episode_return", "step_count", "observation"):
        assert torch.equal(out[key][~mask], before[key][~mask]), key
    assert torch.all(out["time"][mask] == 0) and torch.all(out["step_count"][mask] == 0)
    assert torch.all(out["episode_return"][mask] == 0)
    fresh = out["state"][mask]
    assert torch.equal(fresh[:, 0], fresh[:, 1])  # x̂0 = x0 by default
    assert (fresh.abs() <= 1).all() and not torch.equal(fresh, before["state"][mask])


def test_initial_states_from_a_box_are_inside_and_seeded():
    env = build("env.batch_size=64", "env.x0_low=[-1,0.5]", "env.x0_high=[2,0.75]")
    env.set_seed(123)
    first = env.reset()["state"]
    env.set_seed(123)
    again = env.reset()["state"]
    env.set_seed(124)
    other = env.reset()["state"]
    assert torch.equal(first, again) and not torch.equal(first, other)
    x0 = first[:, 0]
    assert ((x0[:, 0] >= -1) & (x0[:, 0] <= 2)).all()
    assert ((x0[:, 1] >= 0.5) & (x0[:, 1] <= 0.75)).all()
    assert x0[:, 0].std() > 0.5  # spread over the box, not a constant
    assert torch.equal(first[:, 1], x0)


def test_fixed_starts_without_a_box():
    env = build("env.batch_size=2", "env.x0=[2,-1]", "env.xhat0=[0,0]")
    X = env.reset()["state"]
    assert X[:, 0].tolist() == [[2.0, -1.0]] * 2 and X[:, 1].tolist() == [[0.0, 0.0]] * 2


def test_bad_actions_terminate_only_their_env_and_stay_finite():
    env = build("env.batch_size=3", "env.q_u=0.5", "env.bound=null")
    alone = build("env.bound=null", "env.q_u=0.5")
    td, td_alone = env.reset(), alone.reset()
    action = torch.tensor([[0.0], [float("nan")], [1e30]])
    nxt = env.step(td.set("action", action))["next"]
    assert nxt["diverged"][:, 0].tolist() == [False, True, True]
    assert nxt["terminated"][:, 0].tolist() == [False, True, True]
    assert nxt["done"][:, 0].tolist() == [False, True, True]
    assert all_finite(nxt)
    # the healthy env carries on exactly as an env of its own
    nxt_alone = alone.step(td_alone.set("action", torch.zeros(1, 1)))["next"]
    for _ in range(5):
        assert torch.equal(nxt["state"][0], nxt_alone["state"][0])
        nxt = env.step(nxt.clone().set("action", torch.zeros(3, 1)))["next"]
        nxt_alone = alone.step(nxt_alone.clone().set("action", torch.zeros(1, 1)))["next"]
        assert not nxt["done"][0].item() and all_finite(nxt)


def test_a_destabilised_plant_diverges_finitely():
    """A softening cubic spring (b = −50) escapes in finite time under the nominal law."""
    env = build("plant.truth.b=-50", "env.bound=null", "env.batch_size=2")
    r = env.rollout(70, policy=zeros_policy)
    assert r.shape[-1] < 70
    assert r["next", "diverged"][:, -1].all() and r["next", "terminated"][:, -1].all()
    assert not r["next", "diverged"][:, :-1].any()
    assert all_finite(r)
    assert (r["next", "state"].abs() <= env.rules.divergence_bound).all()


def test_u_hat_feature_is_the_nominal_law_at_the_sample_by_hand():
    """u_hat: û(t, x) of the paper's design (model x2' = −2 x2 − 5 x1 + u, a = [1, 1], μ̂ = 1,
    y = sin t − 1) computed here from eq. 6-7 by hand, at the next sample's t and x."""
    box = ("env.x0_low=[-2,-2]", "env.x0_high=[2,2]")
    env = build("env.batch_size=4", "env.features=[e,u_hat]", *box)
    td = env.reset()
    nxt = env.step(td.set("action", torch.tensor([[0.3], [-0.2], [1.0], [0.0]])))["next"]
    t, x = nxt["time"][:, 0], nxt["state"][:, 0, :]
    y, dy, ddy = torch.sin(t) - 1, torch.cos(t), -torch.sin(t)
    e1, e2 = x[:, 0] - y, x[:, 1] - dy
    f = -2 * x[:, 1] - 5 * x[:, 0]
    u_hat = -(e2 + (f - ddy) + torch.sign(e1 + e2))  # a1 = a2 = 1, g = 1
    obs = nxt["observation"]
    assert obs.shape == (4, 3)
    torch.testing.assert_close(obs[:, :2], (x - nxt["state"][:, 1, :]).float())
    torch.testing.assert_close(obs[:, 2], u_hat.float(), rtol=1e-6, atol=1e-6)
