"""The learned baselines: TD3 with the SMC head (TorchRL TD3Loss: twin critics, target policy
smoothing, delayed actor updates) and the unstructured MLP actor, wired through train.py."""

from __future__ import annotations

import json

import pytest
import torch
from torchrl.envs import InitTracker, TransformedEnv
from torchrl.objectives import TD3Loss

from rlsmc.agent.components import (
    critic_params,
    make_actor,
    make_critic,
    make_loss,
    make_optimizers,
    make_target_updater,
    update_schedule,
)
from rlsmc.agent.networks import MLPActor
from rlsmc.agent.update import Updater
from rlsmc.evaluation.policy_io import load_policy
from rlsmc.runtime.errors import ConfigError
from rlsmc.sim.physics import make_loop, make_physics
from rlsmc.training.env import make_env
from rlsmc.training.trainer import train

from .test_train import TINY


def _agent(make_cfg, *overrides: str):
    cfg = make_cfg("+exp=smoke", *overrides)
    physics = make_physics(cfg)
    env = TransformedEnv(make_env(cfg.env, make_loop(cfg, physics)), InitTracker())
    actor = make_actor(cfg.actor, env, physics.smc.a.tolist(), list(cfg.env.features))
    loss = make_loss(cfg.loss, actor, make_critic(cfg.critic, env))
    torch.manual_seed(1)
    batch = env.rollout(12, break_when_any_done=False).reshape(-1)
    batch["action"] = torch.randn_like(batch["action"])
    return cfg, loss, batch


def _grads(loss, params, batch, select) -> list[torch.Tensor | None]:
    for p in loss.parameters():
        p.grad = None
    torch.manual_seed(7)  # the same target-smoothing noise for every call
    select(loss(batch)).backward()
    return [None if p.grad is None else p.grad.clone() for p in params]


def test_td3_twin_critics_start_apart(make_cfg):
    """Two copies of the two-branch critic, re-drawn by TorchRL within each tensor's range:
    identical copies would get identical updates and the min over them would be no min at all.
    (A one-element tensor, the output bias, has an empty range and stays shared.)"""
    _, loss, batch = _agent(make_cfg, "loss=td3")
    assert isinstance(loss, TD3Loss)
    for p in critic_params(loss):
        assert p.shape[0] == 2
        assert p[0].numel() == 1 or not torch.equal(p[0], p[1])
    q = loss(batch)["pred_value"]  # [2, batch]: each copy's Q(s, a)
    assert q.shape[0] == 2 and (q[0] - q[1]).abs().min() > 0


def test_td3_critic_gradient_is_its_value_loss_gradient(make_cfg):
    _, loss, batch = _agent(make_cfg, "loss=td3")
    critic = critic_params(loss)
    both = _grads(loss, critic, batch, lambda o: o["loss_actor"] + o["loss_qvalue"])
    value = _grads(loss, critic, batch, lambda o: o["loss_qvalue"])
    for g_both, g_value in zip(both, value, strict=True):
        torch.testing.assert_close(g_both, g_value, rtol=0, atol=0)
    assert all(g is not None and g.abs().sum() > 0 for g in value)  # both copies learn
    actor_only = _grads(loss, critic, batch, lambda o: o["loss_actor"])
    assert all(g is None or g.abs().sum() == 0 for g in actor_only)


def test_td3_actor_gradient_is_its_actor_loss_gradient(make_cfg):
    _, loss, batch = _agent(make_cfg, "loss=td3")
    actor = list(loss.actor_network_params.values(True, True))
    both = _grads(loss, actor, batch, lambda o: o["loss_actor"] + o["loss_qvalue"])
    alone = _grads(loss, actor, batch, lambda o: o["loss_actor"])
    for g_both, g_alone in zip(both, alone, strict=True):
        torch.testing.assert_close(g_both, g_alone, rtol=0, atol=0)
    value_only = _grads(loss, actor, batch, lambda o: o["loss_qvalue"])
    assert all(g is None or g.abs().sum() == 0 for g in value_only)  # target actor only


def _snapshot(loss) -> dict[str, list[torch.Tensor]]:
    critic = "qvalue" if isinstance(loss, TD3Loss) else "value"
    groups = {
        "actor": loss.actor_network_params,
        "critic": getattr(loss, f"{critic}_network_params"),
        "target_actor": loss.target_actor_network_params,
        "target_critic": getattr(loss, f"target_{critic}_network_params"),
    }
    return {k: [p.detach().clone() for p in v.values(True, True)] for k, v in groups.items()}


def _moved(before, after) -> dict[str, bool]:
    return {
        k: any(not torch.equal(a, b) for a, b in zip(before[k], after[k], strict=True))
        for k in before
    }


@pytest.mark.parametrize("delay", [2, 3])
def test_td3_updates_the_actor_and_targets_every_policy_delay(make_cfg, delay):
    cfg, loss, batch = _agent(make_cfg, "loss=td3", f"loss.policy_delay={delay}")
    opt_actor, opt_critic = make_optimizers(cfg.optim, loss)
    updater = Updater(
        loss,
        opt_actor,
        opt_critic,
        make_target_updater(cfg.optim, loss),
        *update_schedule(cfg.loss),
        None,
    )
    for k in range(2 * delay + 1):
        before = _snapshot(loss)
        out = updater(batch, k)
        moved = _moved(before, _snapshot(loss))
        actor_step = k % delay == 0
        assert moved == {
            "actor": actor_step,
            "critic": True,
            "target_actor": actor_step,
            "target_critic": actor_step,
        }, k
        assert set(out) == ({"loss_actor", "loss_value"} if actor_step else {"loss_value"})


def test_ddpg_updates_everything_every_time(make_cfg):
    cfg, loss, batch = _agent(make_cfg)
    assert update_schedule(cfg.loss) == ("loss_value", 1)
    opt_actor, opt_critic = make_optimizers(cfg.optim, loss)
    updater = Updater(
        loss, opt_actor, opt_critic, make_target_updater(cfg.optim, loss), "loss_value", 1, None
    )
    for k in range(2):
        before = _snapshot(loss)
        updater(batch, k)
        assert all(_moved(before, _snapshot(loss)).values()), k


@pytest.mark.parametrize(
    ("override", "key"),
    [
        ("loss.policy_delay=0", "loss.policy_delay"),
        ("loss.num_qvalue_nets=1", "loss.num_qvalue_nets"),
        ("loss.policy_noise=-0.1", "loss.policy_noise"),
    ],
)
def test_bad_td3_setting_is_a_config_error(make_cfg, override, key):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        _agent(make_cfg, "loss=td3", override)


def test_mlp_actor_has_the_smc_trunks_budget(make_cfg):
    """actor=mlp: the same widths as smc_head, one output (u1) instead of (r, μ_raw)."""
    cfg = make_cfg("actor=mlp")
    smc = make_cfg()
    assert list(cfg.actor.hidden) == list(smc.actor.hidden)
    assert cfg.actor.linear == smc.actor.linear
    physics = make_physics(cfg)
    env = make_env(cfg.env, make_loop(cfg, physics))
    mlp = make_actor(cfg.actor, env, physics.smc.a.tolist(), list(cfg.env.features))
    head = make_actor(smc.actor, env, physics.smc.a.tolist(), list(smc.env.features))
    assert isinstance(mlp.module, MLPActor)
    n_mlp = sum(p.numel() for p in mlp.parameters())
    n_head = sum(p.numel() for p in head.parameters())
    assert n_head - n_mlp == cfg.actor.linear + 1  # the second output row and its bias


@pytest.mark.parametrize("overrides", [["loss=td3"], ["actor=mlp"]], ids=["td3", "mlp"])
def test_learned_baseline_trains_end_to_end(make_cfg, overrides, tmp_path):
    cfg = make_cfg("+exp=smoke", *overrides, *TINY)
    metrics = train(cfg)
    out = tmp_path / "run"
    assert metrics["episodes"] == 2 and metrics["updates"] > 0
    assert all(v is not None for v in metrics["final"]["train_start"]["rms_e"])
    meta = json.loads((out / "policy.json").read_text())
    assert meta["actor"] == cfg.actor.name
    policy, _ = load_policy(out, list(cfg.env.features))
    assert type(policy).__name__ == meta["network"]["class"]
    assert policy(torch.zeros(3, meta["obs_dim"])).shape == (3, 1)
    if overrides == ["loss=td3"]:
        # env steps 8..12 give 12 − 8 + 1 = 5 updates; the actor moves at updates 0, 2, 4
        assert metrics["updates"] == 2 * 6 - 8 + 1
