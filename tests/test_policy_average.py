"""trainer.policy_average: the average of the actor's weights (rlsmc/agent/weight_average.py) is
the closed-form exponential average of the iterates, moves only the updated agents' rows of a
stacked actor, is what a run evaluates and exports while training stays bit for bit the same,
matches between a population's agent and its single run, and resumes exactly."""

from __future__ import annotations

import copy
import json

import pytest
import torch
from torch import nn

from rlsmc.agent.ensemble import agent_state, stack_networks
from rlsmc.agent.weight_average import WeightAverage
from rlsmc.runtime.errors import ConfigError
from rlsmc.runtime.hparams import flat_config
from rlsmc.training.checkpoint import check_resumable
from rlsmc.training.population import PopulationTrainer
from rlsmc.training.trainer import Trainer

from .conftest import compose_config


def load_weights(run_dir) -> dict[str, torch.Tensor]:
    """A run dir's exported policy (policy.pt: the actor's state dict)."""
    return torch.load(run_dir / "policy.pt", weights_only=True)


def exponential_average(iterates: list[dict], w: float, name: str) -> torch.Tensor:
    """avg_n = (1 − w)^n θ_0 + Σ_t w (1 − w)^(n − t) θ_t of parameter `name`, in float64."""
    n = len(iterates) - 1
    want = (1 - w) ** n * iterates[0][name].double()
    for t in range(1, n + 1):
        want += w * (1 - w) ** (n - t) * iterates[t][name].double()
    return want


SHORT = [
    "+exp=smoke",
    "trainer.episodes=6",  # 60 env steps, warm-up 8: 53 updates, one per env step
    "trainer.progress=false",
    "logger.enabled=false",
    "trainer.checkpoint_every=0",
]


def test_the_average_is_the_exponential_average_of_the_iterates():
    """The average after 25 steps is exponential_average of the iterates."""
    torch.manual_seed(0)
    net, w = nn.Linear(3, 2), 0.1
    iterates = [copy.deepcopy(net.state_dict())]
    average = WeightAverage(net, w)
    for _ in range(25):
        with torch.no_grad():
            for p in net.parameters():
                p.add_(torch.randn_like(p))
        average.update()
        iterates.append(copy.deepcopy(net.state_dict()))
    for name, got in average.state_dict().items():
        assert torch.allclose(got.double(), exponential_average(iterates, w, name), atol=1e-6), name


def test_a_stacked_average_moves_only_the_updated_agents_rows():
    torch.manual_seed(1)
    stacked = stack_networks([nn.Sequential(nn.Linear(3, 4), nn.ReLU()) for _ in range(3)])
    average = WeightAverage(stacked, 0.5)
    before = [agent_state(average.module, k) for k in range(3)]
    with torch.no_grad():
        for p in stacked.parameters():
            p.add_(1.0)
    average.update(torch.tensor([True, False, True]))
    for k in range(3):
        now, cur = agent_state(average.module, k), agent_state(stacked, k)
        for name in now:
            want = before[k][name] if k == 1 else (before[k][name] + cur[name]) / 2
            assert torch.allclose(now[name], want, atol=1e-6), (k, name)


class _Recording(Trainer):
    """A Trainer noting the trained actor's weights after every update call (the smoke config
    makes one update per env step)."""

    def update(self) -> None:
        super().update()
        if len(self.agent.buffer) >= int(self.cfg.trainer.warmup_steps):
            self.iterates.append(copy.deepcopy(self.agent.actor.module.state_dict()))


def test_a_run_exports_the_average_and_trains_as_without_it(tmp_path):
    plain = Trainer(compose_config("train", SHORT, tmp_path / "plain")).run()
    w = 0.05
    run = _Recording(
        compose_config("train", [*SHORT, f"trainer.policy_average={w}"], tmp_path / "a")
    )
    run.iterates = [copy.deepcopy(run.agent.actor.module.state_dict())]
    averaged = run.run()
    # training reads nothing of the average: the same episodes, returns and updates
    for key in ("episode_returns", "updates", "env_steps", "skipped_updates"):
        assert averaged[key] == plain[key], key
    assert averaged["final"] != plain["final"]  # what is evaluated is another policy
    # the exported policy (keep=last) is the exponential average of the iterates, and says so
    assert json.loads((tmp_path / "a" / "policy.json").read_text())["policy_average"] == w
    assert "policy_average" not in json.loads((tmp_path / "plain" / "policy.json").read_text())
    exported = load_weights(tmp_path / "a")
    n = len(run.iterates) - 1
    assert n == averaged["updates"] >= 50
    for name, got in exported.items():
        want = exponential_average(run.iterates, w, name)
        assert torch.allclose(got.double(), want, atol=1e-5), name


def test_a_weight_of_one_is_the_run_without_an_average(tmp_path):
    plain = Trainer(compose_config("train", SHORT, tmp_path / "plain")).run()
    one = Trainer(compose_config("train", [*SHORT, "trainer.policy_average=1"], tmp_path / "one"))
    assert one.run()["final"] == plain["final"]


SELECTING = [*SHORT, "trainer.selection_suite=validation", "trainer.keep=best"]


def test_agent_k_with_an_average_matches_its_single_run(tmp_path):
    over = [*SELECTING, "trainer.policy_average=0.05"]
    pop = PopulationTrainer(
        compose_config("train", [*over, "trainer.population=2"], tmp_path / "p")
    )
    agents = pop.run()["agents"]
    for k in range(2):
        single = Trainer(compose_config("train", [*over, f"seed={k}"], tmp_path / f"s{k}")).run()
        assert agents[k]["policy_episode"] == single["policy_episode"]
        got, want = (load_weights(d) for d in (tmp_path / "p" / f"agent_{k}", tmp_path / f"s{k}"))
        assert max(float((got[n] - want[n]).abs().max()) for n in want) <= 1e-5
        suite = ("final", "suites", "validation", "overall", "median_rms_e1")
        a, b = agents[k], single
        for part in suite:
            a, b = a[part], b[part]
        assert a == pytest.approx(b, rel=1e-4)


def test_a_checkpoint_from_before_the_setting_resumes_only_without_it():
    cfg = compose_config("train", SHORT)
    saved = {k: v for k, v in flat_config(cfg).items() if k != "trainer.policy_average"}
    check_resumable(saved, cfg)  # at 0, the value every run had before the key
    with pytest.raises(ConfigError, match=r"trainer\.policy_average=0\.05: not in the checkpoint"):
        check_resumable(saved, compose_config("train", [*SHORT, "trainer.policy_average=0.05"]))


def test_a_checkpoint_holds_the_average(tmp_path):
    """The last checkpoint (written before the run adopts the average as its policy) holds the
    averaged weights beside the trained ones: with keep=last, the exported policy."""
    over = [*SHORT, "trainer.policy_average=0.05", "trainer.checkpoint_every=2"]
    Trainer(compose_config("train", over, tmp_path / "run")).run()
    state = torch.load(tmp_path / "run" / "checkpoint.pt", weights_only=True)
    exported = load_weights(tmp_path / "run")
    assert set(state["average"]) == set(exported)
    assert all(torch.equal(state["average"][n], exported[n]) for n in exported)
