"""The SMC-structured actor head, the critic and the loss wiring."""

from __future__ import annotations

import pytest
import torch
from torchrl.envs import InitTracker, TransformedEnv

from rlsmc.agent.components import make_actor, make_critic, make_loss
from rlsmc.agent.networks import SMCActor, SMCHead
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
