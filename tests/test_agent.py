"""The SMC-structured actor head, the critic and the loss wiring."""

from __future__ import annotations

import pytest
import torch
from torchrl.envs import InitTracker, TransformedEnv

from rlsmc.agent.components import make_actor, make_critic, make_loss
from rlsmc.agent.networks import SMCActor, SMCAffineActor, SMCHead
from rlsmc.sim.physics import make_loop, make_physics
from rlsmc.training.env import make_env


def _actor(squash: str, mu_scale: float = 2.5) -> SMCActor:
    torch.manual_seed(0)
    return SMCActor(2, [0, 1], [1.0, 0.5], [16, 16], 8, squash, mu_scale)


@pytest.mark.parametrize("squash", ["tanh", "sigmoid"])
def test_head_is_minus_r_minus_mu_sign_sigma(squash):
    actor = _actor(squash)
    obs = torch.randn(256, 2) * 3
    raw = actor.trunk(obs)
    r, mu_raw = raw[:, :1], raw[:, 1:]
    squashed = torch.tanh(mu_raw) if squash == "tanh" else torch.sigmoid(mu_raw)
    mu = 2.5 * squashed
    sigma = obs[:, :1] * 1.0 + obs[:, 1:] * 0.5
    expected = -r - mu * torch.sign(sigma)
    torch.testing.assert_close(actor(obs), expected, rtol=0, atol=1e-6)


@pytest.mark.parametrize("squash, low", [("tanh", -1.0), ("sigmoid", 0.0)])
def test_mu_respects_its_bound(squash, low):
    head = SMCHead(squash, mu_scale=3.0)
    mu = head.mu(torch.linspace(-1e3, 1e3, 10001))
    assert mu.max() <= 3.0 and mu.min() >= 3.0 * low
    assert mu.max() > 2.99 and mu.min() < 3.0 * low + 0.01  # the bound is reached, not narrower


def test_head_switches_with_sigma_sign():
    head = SMCHead("tanh", 1.0)
    raw = torch.tensor([[0.3, 0.8], [0.3, 0.8], [0.3, 0.8]])
    u1 = head(raw, torch.tensor([[1.0], [-1.0], [0.0]]))
    mu = torch.tanh(torch.tensor(0.8))
    torch.testing.assert_close(u1[:, 0], torch.stack([-0.3 - mu, -0.3 + mu, torch.tensor(-0.3)]))


@pytest.mark.parametrize("squash", ["tanh", "sigmoid"])
def test_gradients_reach_both_heads(squash):
    actor = _actor(squash)
    obs = torch.randn(64, 2) + 0.5
    actor(obs).sum().backward()
    last = actor.trunk[-1].weight.grad
    assert last.shape[0] == 2
    assert last[0].abs().sum() > 0  # r row
    assert last[1].abs().sum() > 0  # mu row


def _agent(make_cfg):
    cfg = make_cfg("+exp=smoke")
    physics = make_physics(cfg)
    env = TransformedEnv(make_env(cfg.env, make_loop(cfg, physics)), InitTracker())
    actor = make_actor(cfg.actor, env, physics.smc.a.tolist(), list(cfg.env.features))
    critic = make_critic(cfg.critic, env)
    return env, make_loss(cfg.loss, actor, critic)


def test_actor_input_width_comes_from_env_spec(make_cfg):
    cfg = make_cfg("+exp=smoke", "env.features=[e,x,ref]")
    physics = make_physics(cfg)
    env = make_env(cfg.env, make_loop(cfg, physics))
    actor = make_actor(cfg.actor, env, physics.smc.a.tolist(), list(cfg.env.features))
    assert actor.module.trunk[0][0].in_features == 2 + 2 + 3
    td = env.reset()
    assert actor(td)["action"].shape == (1, 1)


def test_critic_gradient_is_the_value_loss_gradient(make_cfg):
    env, loss = _agent(make_cfg)
    torch.manual_seed(1)
    batch = env.rollout(12, break_when_any_done=False).reshape(-1)
    batch["action"] = torch.randn_like(batch["action"])

    def critic_grads(select):
        for p in loss.parameters():
            p.grad = None
        out = loss(batch)
        select(out).backward()
        return [p.grad.clone() for p in loss.value_network_params.values(True, True)]

    both = critic_grads(lambda o: o["loss_actor"] + o["loss_value"])
    value_only = critic_grads(lambda o: o["loss_value"])
    for g_both, g_value in zip(both, value_only, strict=True):
        torch.testing.assert_close(g_both, g_value)
    assert any(g.abs().sum() > 0 for g in value_only)


def test_actor_loss_moves_actor_only(make_cfg):
    env, loss = _agent(make_cfg)
    batch = env.rollout(12, break_when_any_done=False).reshape(-1)
    out = loss(batch)
    out["loss_actor"].backward()
    actor_grads = [p.grad for p in loss.actor_network_params.values(True, True)]
    critic_grads = [p.grad for p in loss.value_network_params.values(True, True)]
    assert any(g is not None and g.abs().sum() > 0 for g in actor_grads)
    assert all(g is None or g.abs().sum() == 0 for g in critic_grads)


def _affine(gain_scale: float = 0.5) -> SMCAffineActor:
    # obs = (e1, e2, x1, x2, y, y', y'', u_hat): trunk reads e and x, û at column 7
    torch.manual_seed(0)
    return SMCAffineActor(
        8, [0, 1], [7], [0, 1, 2, 3], [1.0, 0.5], [16], 8, "tanh", 2.0, gain_scale
    )


def test_affine_head_is_minus_r0_minus_gain_u_hat_minus_mu_sign_sigma():
    actor = _affine()
    obs = torch.randn(256, 8) * 3
    raw = actor.trunk(obs[:, :4])
    r0, mu, rho = raw[:, :1], 2.0 * torch.tanh(raw[:, 1:2]), 0.5 * torch.tanh(raw[:, 2:3])
    sigma = obs[:, :1] + 0.5 * obs[:, 1:2]
    expected = -r0 - rho * obs[:, 7:8] - mu * torch.sign(sigma)
    torch.testing.assert_close(actor(obs), expected, rtol=0, atol=1e-6)
    assert rho.abs().max() < 0.5


def test_affine_head_sees_the_reference_only_through_u_hat():
    actor = _affine()
    obs = torch.randn(64, 8)
    other = obs.clone()
    other[:, 4:7] = torch.randn(64, 3) * 5  # another reference, same e, x and û
    torch.testing.assert_close(actor(other), actor(obs), rtol=0, atol=0)
    other[:, 7] += 1.0  # û moves u1 by −ρ per unit
    rho = actor.gain(actor.trunk(obs[:, :4]))
    torch.testing.assert_close(actor(other) - actor(obs), -rho, rtol=0, atol=1e-5)


def test_affine_gradients_reach_all_three_outputs():
    actor = _affine()
    obs = torch.randn(64, 8) + 0.5
    actor(obs).sum().backward()
    last = actor.trunk[-1].weight.grad
    assert last.shape[0] == 3 and all(last[i].abs().sum() > 0 for i in range(3))


def test_make_actor_places_the_affine_columns(make_cfg):
    cfg = make_cfg("+exp=smoke", "actor=smc_affine", "env.features=[e,x,ref,u_hat]")
    physics = make_physics(cfg)
    env = make_env(cfg.env, make_loop(cfg, physics))
    actor = make_actor(cfg.actor, env, physics.smc.a.tolist(), list(cfg.env.features)).module
    assert isinstance(actor, SMCAffineActor)
    # e1 e2 x1 x2 | y y' y'' | u_hat
    assert actor.spec["e_index"] == [0, 1] and actor.spec["trunk_index"] == [0, 1, 2, 3]
    assert actor.spec["u_hat_index"] == [7] and actor.trunk[0][0].in_features == 4
    td = env.reset()
    assert actor(td["observation"]).shape == (1, 1)


def test_smc_head_trunk_reads_only_its_inputs():
    """actor.inputs: the trunk sees the chosen columns (here not t, column 3), σ still the
    error columns; the output equals a whole-observation actor's on those columns alone."""
    picked = SMCActor(4, [0, 1], [1.0, 0.5], [16, 16], 8, "tanh", 1.0, trunk_index=[0, 1, 2])
    plain = SMCActor(3, [0, 1], [1.0, 0.5], [16, 16], 8, "tanh", 1.0)
    plain.trunk.load_state_dict(picked.trunk.state_dict())
    obs = torch.randn(64, 4)
    other = obs.clone()
    other[:, 3] = 100.0  # t: not read
    torch.testing.assert_close(picked(other), picked(obs), rtol=0, atol=0)
    torch.testing.assert_close(picked(obs), plain(obs[:, :3]), rtol=0, atol=0)
    assert picked.spec["trunk_index"] == [0, 1, 2] and "trunk_index" not in plain.spec


def test_make_actor_places_the_smc_head_inputs(make_cfg):
    cfg = make_cfg("+exp=smoke", "env.features=[e,x,t]", "actor.inputs=[e,x]")
    physics = make_physics(cfg)
    env = make_env(cfg.env, make_loop(cfg, physics))
    actor = make_actor(cfg.actor, env, physics.smc.a.tolist(), list(cfg.env.features)).module
    assert actor.spec["trunk_index"] == [0, 1, 2, 3] and actor.trunk[0][0].in_features == 4
    assert actor(env.reset()["observation"]).shape == (1, 1)


def test_critic_reads_only_its_inputs(make_cfg):
    cfg = make_cfg("+exp=smoke", "env.features=[e,x,u_hat]", "critic.inputs=[e,x]")
    physics = make_physics(cfg)
    env = make_env(cfg.env, make_loop(cfg, physics))
    critic = make_critic(cfg.critic, env, list(cfg.env.features), 2).module
    obs, action = torch.randn(32, 5), torch.randn(32, 1)
    other = obs.clone()
    other[:, 4] = 100.0  # u_hat: not read
    torch.testing.assert_close(critic(other, action), critic(obs, action), rtol=0, atol=0)
    other[:, 0] += 1.0  # e1: read
    assert (critic(other, action) - critic(obs, action)).abs().max() > 0
