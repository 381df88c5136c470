"""End-to-end training through Hydra with tiny budgets, exports and determinism."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import torch
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

from rlsmc.evaluation.policy_io import load_policy
from rlsmc.runtime.errors import ConfigError
from rlsmc.training.trainer import train

from .conftest import CONF, ROOT, compose_config

TINY = [
    "trainer.episodes=2",
    "trainer.eval_every=1",
    "trainer.checkpoint_every=1",
    "trainer.warmup_steps=8",
    "trainer.progress=false",
    "env.horizon=6",
    "buffer.batch_size=8",
    "actor.hidden=[8]",
    "actor.linear=4",
    "critic.obs_hidden=[8]",
    "critic.action_hidden=[8]",
    "critic.joint_hidden=[8]",
]


def _script(name: str, *args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, str(ROOT / "scripts" / name), *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=300,
    )


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory) -> Path:
    run_dir = tmp_path_factory.mktemp("smoke") / "run"
    proc = _script("train.py", "+exp=smoke", f"hydra.run.dir={run_dir}")
    assert proc.returncode == 0, proc.stderr[-3000:]
    return run_dir


def test_smoke_writes_metrics_policy_and_events(smoke_run):
    metrics = json.loads((smoke_run / "metrics.json").read_text())
    for name in ("train_start", "generalisation"):
        final = metrics["final"][name]
        assert len(final["rms_e"]) == 2 and final["ts"] == 0.1
        assert (smoke_run / f"eval_{name}" / "trajectory.csv").is_file()
    assert metrics["final"]["generalisation"]["x0"] == [2.0, -1.0]
    assert metrics["episodes"] == 3 and metrics["seed"] == 0
    assert metrics["env_steps"] == 3 * 10  # 3 episodes of horizon 10, none terminated early
    assert metrics["updates"] == metrics["env_steps"] - 8 + 1  # one per step after warm-up
    assert "episodes_to_threshold" in metrics and metrics["wall_time_s"] > 0
    assert (smoke_run / "policy.pt").is_file()
    meta = json.loads((smoke_run / "policy.json").read_text())
    assert meta["observation"] == ["e1", "e2"] and meta["obs_dim"] == 2
    events = list((smoke_run / "tb").glob("events.out.tfevents.*"))
    assert events and sum(p.stat().st_size for p in events) > 1000

    acc = EventAccumulator(str(smoke_run / "tb"))
    acc.Reload()
    tags = acc.Tags()["scalars"]
    for tag in (
        "train/episode_return",
        "train/loss_actor",
        "eval/train_start/rms_e1",
        "time/env_steps_per_s",
    ):
        assert tag in tags, tags
    returns = acc.Scalars("train/episode_return")
    assert [e.step for e in returns] == [10, 20, 30]  # env steps on the x-axis
    assert "eval/train_start" in acc.Tags()["images"]


def test_exported_policy_matches_module(smoke_run):
    ckpt = torch.load(smoke_run / "checkpoint.pt", weights_only=True)  # plain data only
    exported, meta = load_policy(smoke_run, ["e"])
    assert meta["format"] == "state_dict" and meta["network"]["class"] == "SMCActor"
    from rlsmc.agent.networks import SMCActor

    actor = SMCActor(2, [0, 1], [1.0, 1.0], [16, 16], 8, "tanh", 1.0)
    params = {
        k.removeprefix("actor_network_params.module.").replace(".", ".", 1): v
        for k, v in ckpt["loss"].items()
        if k.startswith("actor_network_params.")
    }
    actor.load_state_dict(params, strict=False)
    obs = torch.randn(512, 2) * 2
    torch.testing.assert_close(exported(obs), actor(obs), rtol=0, atol=0)
    assert exported(obs).shape == (512, 1)


def test_evaluate_reloads_a_trained_policy(smoke_run, tmp_path):
    proc = _script(
        "evaluate.py",
        "+exp=smoke",
        "controller=policy",
        f"policy.run_dir={smoke_run}",
        f"hydra.run.dir={tmp_path / 'ev'}",
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    again = json.loads((tmp_path / "ev" / "metrics.json").read_text())
    trained = json.loads((smoke_run / "eval_train_start" / "metrics.json").read_text())
    # Equal up to float32 rounding, which differs by CPU: on an AMD EPYC the replay's RMS e1 from
    # [0, 0] (2.9e-4) is 8e-10 (2.8e-6 relative) off the training's final evaluation; on the
    # Intel Xeons of earlier sessions it was within 1e-6.
    assert again["rms_e"] == pytest.approx(trained["rms_e"], rel=1e-5)
    assert again["return"] == pytest.approx(trained["return"], rel=1e-5)


def test_evaluate_rejects_a_missing_policy(tmp_path):
    proc = _script(
        "evaluate.py",
        "controller=policy",
        f"policy.run_dir={tmp_path / 'nope'}",
        f"hydra.run.dir={tmp_path / 'ev'}",
    )
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        f"rlsmc: error: policy.run_dir={tmp_path / 'nope'}: no policy.pt there"
    ]
    assert not (tmp_path / "ev").exists()


EXPERIMENTS = sorted(p.stem for p in (CONF / "exp").glob("*.yaml"))


@pytest.mark.parametrize("exp", EXPERIMENTS)
def test_every_experiment_trains_with_a_tiny_budget(exp, make_cfg):
    cfg = make_cfg(f"+exp={exp}", *TINY)
    metrics = train(cfg)
    for m in metrics.get("agents", [metrics]):  # a population: each agent is a run
        assert m["episodes"] == 2
        assert all(v is not None for v in m["final"]["train_start"]["rms_e"])


def test_same_seed_same_returns_and_weights(make_cfg, tmp_path):
    runs = []
    for i in range(2):
        cfg = make_cfg("+exp=smoke", *TINY, "seed=3")
        cfg.paths.output_dir = str(tmp_path / f"r{i}")
        runs.append(train(cfg))
    assert runs[0]["episode_returns"] == runs[1]["episode_returns"]
    assert runs[0]["final"] == runs[1]["final"]
    w = [
        torch.load(tmp_path / f"r{i}" / "checkpoint.pt", weights_only=True)["loss"]
        for i in range(2)
    ]
    for key in w[0]:
        torch.testing.assert_close(w[0][key], w[1][key], rtol=0, atol=0)


def test_different_seeds_differ(make_cfg, tmp_path):
    out = []
    for seed in (0, 1):
        cfg = make_cfg("+exp=smoke", *TINY, f"seed={seed}")
        cfg.paths.output_dir = str(tmp_path / f"s{seed}")
        out.append(train(cfg)["episode_returns"])
    assert out[0] != out[1]


def test_train_config_error_is_one_line_and_leaves_nothing(tmp_path):
    proc = _script("train.py", "+exp=smoke", "actor.squash=relu", f"hydra.run.dir={tmp_path / 'r'}")
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert lines == ["rlsmc: error: actor.squash='relu': must be one of tanh, sigmoid"]
    assert not (tmp_path / "r").exists()


def test_multirun_into_a_temp_dir(tmp_path):
    sweep = tmp_path / "sweep"
    proc = _script(
        "train.py",
        "-m",
        "+exp=smoke",
        "seed=0,1",
        "trainer.episodes=1",
        f"hydra.sweep.dir={sweep}",
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    jobs = sorted(p for p in sweep.iterdir() if p.is_dir() and (p / "metrics.json").exists())
    assert len(jobs) == 2
    seeds = sorted(json.loads((j / "metrics.json").read_text())["seed"] for j in jobs)
    assert seeds == [0, 1]


def test_keep_best_exports_the_best_evaluated_policy(make_cfg, tmp_path):
    cfg = make_cfg("+exp=smoke", "trainer.episodes=5", "trainer.eval_every=1", "trainer.keep=best")
    metrics = train(cfg)
    acc = EventAccumulator(str(Path(cfg.paths.output_dir) / "tb"))
    acc.Reload()
    evals = [e.value for e in acc.Scalars("eval/train_start/rms_e1")]
    assert len(evals) == 5  # episodes 1..4 and the final one
    best = min(range(len(evals)), key=evals.__getitem__)
    final = metrics["final"]["train_start"]["rms_e"][0]
    assert final == pytest.approx(evals[best], rel=1e-5)
    assert metrics["policy_episode"] == best + 1
    exported = json.loads(
        (Path(cfg.paths.output_dir) / "eval_train_start" / "metrics.json").read_text()
    )
    assert exported["rms_e"][0] == pytest.approx(final, rel=1e-12)


@pytest.mark.parametrize(
    "logger", ["logger.enabled=false", "logger.figures=false", "logger.enabled=true"]
)
def test_no_figure_is_left_open(logger, make_cfg):
    """Every evaluation's closed-loop figure is closed, written or not (a long run or a population
    would otherwise hold hundreds of pyplot figures)."""
    import matplotlib.pyplot as plt

    plt.close("all")
    train(make_cfg("+exp=smoke", "trainer.episodes=3", "trainer.eval_every=1", logger))
    assert plt.get_fignums() == []


def _image_steps(run_dir: Path, tag: str) -> list[int]:
    acc = EventAccumulator(str(run_dir / "tb"), size_guidance={"images": 0})
    acc.Reload()
    return [e.step for e in acc.Images(tag)]


def test_figure_every_draws_fewer_images_and_changes_nothing_else(tmp_path):
    """logger.figure_every=3 with eval_every=1 over 7 episodes: the closed-loop images of the
    evaluations after episodes 3 and 6 and of the last one (after episode 7), at those
    evaluations' env steps (of the 7 of figure_every=1); every metric the same as with images at
    each evaluation."""
    args = ("+exp=smoke", "trainer.episodes=7", "trainer.eval_every=1", "trainer.keep=best")
    every = compose_config("train", [*args], tmp_path / "every")
    sparse = compose_config("train", [*args, "logger.figure_every=3"], tmp_path / "sparse")
    m_every, m_sparse = train(every), train(sparse)
    tag = "eval/train_start"
    all_steps = _image_steps(Path(every.paths.output_dir), tag)
    scalars = EventAccumulator(str(Path(every.paths.output_dir) / "tb"))
    scalars.Reload()
    eval_steps = [e.step for e in scalars.Scalars("eval/train_start/rms_e1")]
    assert all_steps == eval_steps and len(eval_steps) == 7  # after episodes 1..6, the last
    per_episode = eval_steps[0]  # smoke: a fixed horizon, so env steps = episodes × horizon
    want = [3 * per_episode, 6 * per_episode, 7 * per_episode]
    assert _image_steps(Path(sparse.paths.output_dir), tag) == want
    for key in ("final", "episode_returns", "policy_episode", "episodes_to_threshold"):
        assert m_sparse[key] == m_every[key]


def test_figure_every_below_one_is_refused(make_cfg):
    with pytest.raises(ConfigError, match=r"logger.figure_every=0: must be an integer >= 1"):
        train(make_cfg("+exp=smoke", "logger.figure_every=0"))
