"""The performance changes keep the math: foreach soft update = Polyak average, fused Adam =
Adam, the benchmark's plain loop = the pipeline's update, compiled env = eager env, the gym
wrapper = the TorchRL env. (Speed itself is measured by `python -m benchmarks`, never here.)"""

from __future__ import annotations

import copy

import pytest
import torch
from torchrl.objectives import SoftUpdate

from benchmarks.agent import make_agent, paper_config
from benchmarks.plain import PlainDDPG
from rlsmc.agent.target import ForeachSoftUpdate
from rlsmc.sim.physics import make_loop, make_physics
from rlsmc.training.env import make_env

SMOKE = "smoke"


def _params(module) -> list[torch.Tensor]:
    return [p.detach().clone() for p in module.parameters()]


def test_foreach_soft_update_is_the_polyak_average():
    agent = make_agent(paper_config(exp=SMOKE), fill=8)
    loss = agent.loss
    reference = copy.deepcopy(loss)
    ours, theirs = ForeachSoftUpdate(loss, tau=0.25), SoftUpdate(reference, tau=0.25)
    for lo in (loss, reference):  # move the sources away from the targets, identically
        torch.manual_seed(1)
        with torch.no_grad():
            for params in (lo.actor_network_params, lo.value_network_params):
                for p in params.values(True, True):
                    if p.requires_grad:
                        p.add_(torch.randn_like(p))
    before = loss.target_value_network_params.clone()
    source = loss.value_network_params.clone()
    ours.step()
    theirs.step()
    for key, target in loss.target_value_network_params.items(True, True):
        expected = before[key] + 0.25 * (source[key] - before[key])  # θ' + τ(θ − θ')
        torch.testing.assert_close(target, expected, rtol=1e-6, atol=1e-7)
    for a, b in zip(
        loss.target_actor_network_params.values(True, True),
        reference.target_actor_network_params.values(True, True),
        strict=True,
    ):
        assert torch.equal(a, b)  # bitwise SoftUpdate's


def test_fused_adam_follows_adam():
    torch.manual_seed(0)
    w = torch.randn(64, 32)
    fused, plain = w.clone().requires_grad_(), w.clone().requires_grad_()
    opts = [torch.optim.Adam([fused], lr=1e-2, fused=True), torch.optim.Adam([plain], lr=1e-2)]
    for step in range(20):
        g = torch.randn(64, 32, generator=torch.Generator().manual_seed(step))
        for p, opt in zip((fused, plain), opts, strict=True):
            p.grad = g.clone()
            opt.step()
    torch.testing.assert_close(fused, plain, rtol=1e-5, atol=1e-6)
    assert not torch.equal(fused, w)


@pytest.mark.parametrize("fused", [False, True])
def test_plain_loop_has_the_pipelines_math(fused):
    """The benchmark's textbook loop, from the same weights and rows, lands on the pipeline's
    weights (actor, critic and both targets)."""
    agent = make_agent(paper_config([f"optim.fused={str(fused).lower()}"], exp=SMOKE), fill=40)
    plain = PlainDDPG(agent)
    start = _params(plain.critic)
    for step in range(3):
        rows = torch.randperm(len(agent.buffer), generator=torch.Generator().manual_seed(step))
        rows = rows[: plain.batch]
        assert agent.updater(agent.buffer[rows], step) is not None
        plain.update(rows)
    loss = agent.loss
    pairs = [
        (loss.actor_network_params, plain.actor),
        (loss.value_network_params, plain.critic),
        (loss.target_actor_network_params, plain.actor_t),
        (loss.target_value_network_params, plain.critic_t),
    ]
    for params, module in pairs:
        ours = dict(params.flatten_keys(".").items())
        for name, p in module.named_parameters():
            key = next(k for k in ours if k.endswith(name))
            torch.testing.assert_close(ours[key], p.detach(), rtol=1e-4, atol=1e-6)
    assert any(
        not torch.equal(a, b) for a, b in zip(start, _params(plain.critic), strict=True)
    )  # moved


def test_benchmark_update_counts_like_the_trainer():
    """BenchAgent.update is the trainer's replay update: a finite batch counts an update, a
    non-finite loss changes no weight and counts a skipped update."""
    agent = make_agent(paper_config(exp=SMOKE), fill=8)
    assert set(agent.update()) == {"loss_actor", "loss_value"}
    assert (agent.updates, agent.skipped_updates) == (1, 0)
    agent.buffer.storage._storage["next", "reward"].fill_(float("nan"))
    before = _params(agent.critic)
    assert agent.update() == {}
    assert (agent.updates, agent.skipped_updates) == (1, 1)
    assert all(torch.equal(a, b) for a, b in zip(before, _params(agent.critic), strict=True))


def test_bf16_autocast_update_moves_like_float32():
    """bf16 matrix multiplies: the first update's weight change points the same way as fp32's."""
    agents = [
        make_agent(paper_config([f"optim.bf16_autocast={b}"], exp=SMOKE), fill=40)
        for b in ("false", "true")
    ]
    start = _params(agents[0].critic)
    rows = torch.arange(8)
    deltas = []
    for agent in agents:
        assert agent.updater(agent.buffer[rows], 0) is not None
        deltas.append(
            torch.cat(
                [(p - s).flatten() for p, s in zip(_params(agent.critic), start, strict=True)]
            )
        )
    cos = torch.nn.functional.cosine_similarity(deltas[0], deltas[1], dim=0)
    assert cos > 0.9
    assert not torch.equal(deltas[0], deltas[1])  # bf16 did round differently


def _trajectory(loop, steps: int = 15) -> torch.Tensor:
    g = torch.Generator().manual_seed(0)
    X = 4 * torch.rand(3, 2, 2, generator=g, dtype=torch.float64) - 2
    t, u1 = torch.zeros(3, dtype=torch.float64), torch.full((3,), 0.3, dtype=torch.float64)
    out = [X]
    for _ in range(steps):
        t, X = loop.step(t, X, u1)
        out.append(X)
    return torch.stack(out)


@pytest.mark.slow  # torch.compile of one sample: ~1-2 min on 2 loaded cores
def test_compiled_env_gives_the_eager_trajectories():
    cfg = paper_config(["env.compile=true"])
    physics = make_physics(cfg)
    eager = _trajectory(make_loop(cfg, physics, compile=False))
    compiled = _trajectory(make_loop(cfg, physics))
    torch.testing.assert_close(compiled, eager, rtol=1e-12, atol=1e-12)


def test_gym_wrapper_is_the_torchrl_env():
    pytest.importorskip("gymnasium")
    from rlsmc.training.gym_env import PlantGym

    cfg = paper_config(["env.batch_size=1"])
    loop = make_loop(cfg, make_physics(cfg))
    gym_env, env = PlantGym(loop, cfg.env), make_env(cfg.env, loop)
    obs, _ = gym_env.reset()
    td = env.reset()
    for k in range(12):
        u1 = 0.1 * (k - 6)
        obs, reward, terminated, truncated, _ = gym_env.step([u1])
        td = env.step(td.set("action", torch.tensor([[u1]])))["next"]
        torch.testing.assert_close(torch.as_tensor(obs), td["observation"][0])
        assert reward == pytest.approx(float(td["reward"]), rel=1e-6, abs=1e-7)
        assert terminated == bool(td["terminated"]) and truncated == bool(td["truncated"])
        if terminated or truncated:
            break


@pytest.mark.parametrize(
    "key", ["optim.fused", "optim.bf16_autocast", "env.compile", "eval.compile"]
)
def test_new_switches_are_typed(key):
    from rlsmc.runtime.errors import ConfigError

    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        paper_config([f"{key}=3"])
