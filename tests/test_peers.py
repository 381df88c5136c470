"""Stable-Baselines3 peers (scripts/train_peer.py): the exported actor is SB3's deterministic
action, a tiny run writes a standard run dir that scripts/evaluate.py controller=policy
reproduces, on our sample budget and deterministically for a fixed seed."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from rlsmc.agent.networks import layer_spec
from rlsmc.runtime.errors import ConfigError
from rlsmc.sim.physics import make_loop, make_physics
from rlsmc.training.peer_actor import peer_actor
from rlsmc.training.peers import make_model, sample_budget, train_peer

from .conftest import ROOT, compose_config

pytest.importorskip("stable_baselines3")  # the bench extra

# 12 episodes of 10 samples: 120 env samples, past SB3's learning_starts = 100, so the policy
# exported has had 20 gradient steps.
TINY = ["+exp=smoke", "trainer.episodes=12", "logger.figures=false"]


def _script(name: str, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, str(ROOT / "scripts" / name), *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )


@pytest.mark.parametrize("algo", ["td3", "sac"])
def test_exported_actor_is_sb3s_deterministic_action(algo):
    cfg = compose_config("train_peer", ["+exp=smoke", f"peer={algo}", "peer.action_bound=7.5"])
    model = make_model(cfg, make_loop(cfg, make_physics(cfg)))
    module = peer_actor(model)
    last = module.net[-2]  # the last Linear: scaled up so that tanh saturates on some inputs
    with torch.no_grad():
        last.weight.mul_(200.0)
    obs = torch.randn(64, 2, generator=torch.Generator().manual_seed(1))
    expected, _ = model.predict(obs.numpy(), deterministic=True)
    with torch.no_grad():
        u1 = module(obs)
    assert u1.shape == (64, 1)
    torch.testing.assert_close(u1, torch.as_tensor(expected), rtol=0, atol=1e-5)
    assert float(u1.max()) > 7.0 and float(u1.min()) < -7.0 and float(u1.abs().max()) <= 7.5
    widths = {"td3": [[2, 400], [400, 300], [300, 1]], "sac": [[2, 256], [256, 256], [256, 1]]}
    spec = layer_spec(module.net)
    assert [s["linear"] for s in spec if "linear" in s] == widths[algo]  # SB3's default net_arch
    assert spec[-1] == {"activation": "tanh"}


def test_sample_budget_is_ours():
    cfg = compose_config("train_peer", ["+exp=paper_improved", "env.batch_size=4"])
    assert sample_budget(cfg) == 150 * 70  # the trainer's episodes count all copies
    cfg = compose_config("train_peer", ["+exp=paper", "peer.total_timesteps=123"])
    assert sample_budget(cfg) == 123


@pytest.fixture(scope="module")
def peer_run(tmp_path_factory) -> Path:
    run_dir = tmp_path_factory.mktemp("peer") / "td3"
    proc = _script("train_peer.py", *TINY, f"hydra.run.dir={run_dir}")
    assert proc.returncode == 0, proc.stderr[-3000:]
    return run_dir


def test_peer_run_dir_and_evaluate_reproduces_it(peer_run, tmp_path):
    metrics = json.loads((peer_run / "metrics.json").read_text())
    assert metrics["env_steps"] == 12 * 10 and metrics["episodes"] == 12  # none ended early
    assert len(metrics["episode_returns"]) == 12 and metrics["seed"] == 0
    assert metrics["peer"]["algo"] == "td3" and metrics["peer"]["total_timesteps"] == 120
    assert metrics["peer"]["hyperparameters"]["learning_starts"] == 100  # SB3's default
    for name in ("train_start", "generalisation"):
        assert (peer_run / f"eval_{name}" / "trajectory.csv").is_file()
    meta = json.loads((peer_run / "policy.json").read_text())
    assert meta["features"] == ["e"] and meta["observation"] == ["e1", "e2"]
    assert meta["action_bound"] == [-20.0, 20.0]
    out = tmp_path / "eval"
    proc = _script(
        "evaluate.py",
        "+exp=smoke",
        "controller=policy",
        f"policy.run_dir={peer_run}",
        f"hydra.run.dir={out}",
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    evaluated = json.loads((out / "metrics.json").read_text())["starts"]
    for name, final in metrics["final"].items():
        assert evaluated[name]["rms_e"][0] == pytest.approx(final["rms_e"][0], abs=1e-6)
        assert evaluated[name]["tv_u"] == pytest.approx(final["tv_u"], rel=1e-6)
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    acc = EventAccumulator(str(peer_run / "tb"))
    acc.Reload()
    returns = acc.Scalars("train/episode_return")
    assert [e.step for e in returns] == [10 * k for k in range(1, 13)]  # env steps on x
    evaluated_at = [e.step for e in acc.Scalars("eval/train_start/rms_e1")]
    assert evaluated_at == [20 * k for k in range(1, 7)]  # every 2 episodes, the last: final


def test_same_seed_same_run(peer_run, tmp_path):
    """Deterministic on CPU; the periodic evaluations (none here) draw on no training RNG."""
    cfg = compose_config("train_peer", [*TINY, "trainer.eval_every=0"], tmp_path / "again")
    again = train_peer(cfg)
    first = json.loads((peer_run / "metrics.json").read_text())
    assert again["episode_returns"] == first["episode_returns"]
    assert again["final"]["train_start"]["rms_e"] == first["final"]["train_start"]["rms_e"]


def test_env_copies_share_the_budget(tmp_path):
    """env.batch_size = 2: two PlantGym copies share our budget of 4 episodes × 10 samples = 40
    env samples (what our trainer collects with the same settings), i.e. 4 episodes of 10."""
    overrides = ["+exp=smoke", "trainer.episodes=4", "env.batch_size=2", "trainer.eval_every=0"]
    metrics = train_peer(compose_config("train_peer", overrides, tmp_path / "run"))
    assert metrics["env_steps"] == 40 and metrics["peer"]["total_timesteps"] == 40
    assert metrics["episodes"] == 4 and len(metrics["episode_returns"]) == 4
    assert (tmp_path / "run" / "policy.pt").is_file()


@pytest.mark.parametrize(
    ("override", "key"),
    [
        ("peer.algo=ppo", "peer.algo"),
        ("peer.action_bound=0", "peer.action_bound"),
        ("+peer.kwargs.bogus=1", "peer.kwargs"),
        ("peer.action_noise_std=-1", "peer.action_noise_std"),
        ("trainer.policy_average=0.01", "trainer.policy_average"),
    ],
)
def test_bad_peer_settings_are_config_errors(tmp_path, override, key):
    cfg = compose_config("train_peer", ["+exp=smoke", override], tmp_path / "run")
    with pytest.raises(ConfigError, match=rf"^{key}"):
        train_peer(cfg)
    assert not (tmp_path / "run" / "metrics.json").exists()


def test_peer_selects_on_validation_and_reports_test_once(tmp_path, suite_calls):
    """Same footing as our trainer: keep=best by the validation suite's (median, p90), the test
    suite evaluated once, on the kept policy, after every validation evaluation."""
    from rlsmc.evaluation.aggregates import selection_key

    calls = suite_calls
    overrides = [
        *TINY,
        "trainer.eval_every=4",
        "trainer.keep=best",
        "trainer.selection_suite=validation",
        "trainer.report_suites=[test]",
    ]
    metrics = train_peer(compose_config("train_peer", overrides, tmp_path / "run"))
    names = [n for n, _ in calls]
    assert names[-1] == "test" and names.count("test") == 1
    assert set(names[:-1]) == {"validation"}
    # evaluations after episodes 4 and 8 (not at the budget's end), the last policy, the kept one
    assert len(names) == 2 + 1 + 1 + 1
    keys = [selection_key(agg) for _, agg in calls[:3]]
    assert metrics["policy_episode"] == [4, 8, 12][keys.index(min(keys))]
    assert metrics["final"]["suites"]["test"]["overall"] == calls[-1][1]
    assert (tmp_path / "run" / "suite_test.json").is_file()
