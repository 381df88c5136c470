"""Checkpoints: a run killed with SIGKILL at any moment and resumed ends exactly like an
uninterrupted run of the same seed (CPU)."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch
from omegaconf import OmegaConf

from .conftest import ROOT

ARGS = [
    "+exp=smoke",
    "trainer.episodes=8",
    "trainer.checkpoint_every=1",
    "trainer.eval_every=1",
    "logger.figures=false",
]
COMPARED = (
    "final",
    "episode_returns",
    "episodes_to_threshold",
    "episodes",
    "env_steps",
    "updates",
    "diverged_episodes",
    "skipped_updates",
    "seed",
)


def _train(*args: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, str(ROOT / "scripts" / "train.py"), *ARGS, *args],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )


def _result(run_dir: Path) -> dict:
    metrics = json.loads((run_dir / "metrics.json").read_text())
    return {k: metrics[k] for k in COMPARED}


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> dict:
    run_dir = tmp_path_factory.mktemp("ref") / "run"
    proc = _train(f"hydra.run.dir={run_dir}")
    assert proc.wait(timeout=300) == 0, proc.stderr.read()
    return _result(run_dir)


@pytest.mark.parametrize("kill_after_s", [2.5, 3.5, 4.5])
def test_sigkill_then_resume_matches_uninterrupted(reference, tmp_path, kill_after_s):
    run_dir = tmp_path / "run"
    proc = _train(f"hydra.run.dir={run_dir}")
    time.sleep(kill_after_s)
    killed = proc.poll() is None
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    attempts = 0
    while not (run_dir / "metrics.json").exists() or not _complete(run_dir):
        attempts += 1
        assert attempts < 10
        if (run_dir / "checkpoint.pt").exists():
            proc = _train(f"trainer.resume={run_dir}", f"hydra.run.dir={tmp_path / f'r{attempts}'}")
        else:  # killed before the first checkpoint: nothing to resume, start again
            proc = _train(f"hydra.run.dir={run_dir}")
        assert proc.wait(timeout=300) == 0, proc.stderr.read()
    assert _result(run_dir) == reference
    assert killed or (run_dir / "metrics.json").exists()


def _complete(run_dir: Path) -> bool:
    return json.loads((run_dir / "metrics.json").read_text())["episodes"] == 8


SELECTING = ("trainer.selection_suite=validation", "trainer.keep=best")


def _holds_a_selection_key(run_dir: Path) -> bool:
    try:
        state = torch.load(run_dir / "checkpoint.pt", weights_only=True)
    except (OSError, RuntimeError, EOFError):
        return False
    return state["counters"]["best_validation"] is not None


@pytest.mark.parametrize("average", [(), ("trainer.policy_average=0.05",)])
def test_a_run_selecting_on_validation_resumes_exactly(tmp_path, average):
    """Killed after a validation evaluation (the checkpoint then holds the best selection key, a
    list; None before it), the resumed run ends like the uninterrupted one, kept policy included;
    with trainer.policy_average, the average of the actor's weights is restored too."""
    selecting = (*SELECTING, *average)
    ref = tmp_path / "ref"
    proc = _train(*selecting, f"hydra.run.dir={ref}")
    assert proc.wait(timeout=300) == 0, proc.stderr.read()
    run_dir = tmp_path / "run"
    proc = _train(*selecting, f"hydra.run.dir={run_dir}")
    deadline = time.time() + 120
    while not _holds_a_selection_key(run_dir) and time.time() < deadline:
        time.sleep(0.05)
    killed = proc.poll() is None
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert killed
    resumed = _train(*selecting, f"trainer.resume={run_dir}", f"hydra.run.dir={tmp_path / 'r'}")
    assert resumed.wait(timeout=300) == 0, resumed.stderr.read()
    assert _result(run_dir) == _result(ref)
    kept = [json.loads((d / "metrics.json").read_text())["policy_episode"] for d in (run_dir, ref)]
    assert kept[0] == kept[1]
    policies = [torch.load(d / "policy.pt", weights_only=True) for d in (run_dir, ref)]
    assert all(torch.equal(policies[0][n], policies[1][n]) for n in policies[1])


def test_resume_from_a_missing_dir_is_one_line(tmp_path):
    proc = _train(f"trainer.resume={tmp_path / 'gone'}", f"hydra.run.dir={tmp_path / 'r'}")
    assert proc.wait(timeout=120) == 2
    assert proc.stderr.read().strip().splitlines() == [
        f"rlsmc: error: trainer.resume={tmp_path / 'gone'}: no such run dir"
    ]


def test_resume_from_a_corrupt_checkpoint_is_one_line(tmp_path):
    (tmp_path / "old").mkdir()
    (tmp_path / "old" / "checkpoint.pt").write_bytes(b"not a checkpoint")
    proc = _train(f"trainer.resume={tmp_path / 'old'}", f"hydra.run.dir={tmp_path / 'r'}")
    assert proc.wait(timeout=120) == 2
    err = proc.stderr.read().strip().splitlines()
    assert len(err) == 1 and "corrupt checkpoint.pt" in err[0]


def test_resume_with_another_config_is_refused(tmp_path):
    run_dir = tmp_path / "run"
    proc = _train(f"hydra.run.dir={run_dir}", "trainer.episodes=2")
    assert proc.wait(timeout=300) == 0
    proc = _train(f"trainer.resume={run_dir}", "env.q_u=0.5", f"hydra.run.dir={tmp_path / 'r'}")
    assert proc.wait(timeout=120) == 2
    err = proc.stderr.read().strip().splitlines()
    assert len(err) == 1 and err[0].startswith("rlsmc: error: ") and "env.q_u=0.5" in err[0]


def test_a_finished_run_trained_on_ends_like_the_longer_run(reference, tmp_path):
    """trainer.episodes may grow on resume: a finished 4-episode run trained on to 8 episodes
    ends exactly like the uninterrupted 8-episode run (the learning rates are constant)."""
    run_dir = tmp_path / "run"
    proc = _train("trainer.episodes=4", f"hydra.run.dir={run_dir}")
    assert proc.wait(timeout=300) == 0, proc.stderr.read()
    assert _result(run_dir)["episodes"] == 4
    first = _loop_time(run_dir)
    resumed = _train(f"trainer.resume={run_dir}", f"hydra.run.dir={tmp_path / 'r'}")
    assert resumed.wait(timeout=300) == 0, resumed.stderr.read()
    assert _result(run_dir) == reference
    # the loop's CPU time counts both segments: the checkpoint carried the first one's
    then = _loop_time(run_dir)
    assert first["cpu_total"] == first["cpu"] > 0
    assert then["cpu_total"] == pytest.approx(first["cpu"] + then["cpu"], rel=1e-12)
    # the dir records the budget it ended with, as if started with it
    _assert_budget_recorded(run_dir, 8)


def _loop_time(run_dir: Path) -> dict:
    return json.loads((run_dir / "metrics.json").read_text())["loop_time_s"]


def _assert_budget_recorded(run_dir: Path, episodes: int) -> None:
    for name in ("config.resolved.yaml", ".hydra/config.yaml"):
        assert OmegaConf.load(run_dir / name).trainer.episodes == episodes
    overrides = [str(o) for o in OmegaConf.load(run_dir / ".hydra" / "overrides.yaml")]
    assert [o for o in overrides if o.startswith("trainer.episodes=")] == [
        f"trainer.episodes={episodes}"
    ]


@pytest.mark.parametrize(
    ("first", "then", "rule"),
    [
        (["trainer.episodes=2"], ["trainer.episodes=1"], "below the checkpoint's 2"),
        (
            ["trainer.episodes=2", "optim.lr_decay_to=0.5"],
            ["optim.lr_decay_to=0.5"],
            "learning-rate schedule depends on it",
        ),
    ],
    ids=["shrunk", "decaying-rate"],
)
def test_a_budget_that_cannot_change_is_refused(tmp_path, first, then, rule):
    run_dir = tmp_path / "run"
    proc = _train(f"hydra.run.dir={run_dir}", *first)
    assert proc.wait(timeout=300) == 0, proc.stderr.read()
    proc = _train(f"trainer.resume={run_dir}", *then, f"hydra.run.dir={tmp_path / 'r'}")
    assert proc.wait(timeout=120) == 2
    err = proc.stderr.read().strip().splitlines()
    assert len(err) == 1 and err[0].startswith("rlsmc: error: trainer.episodes=") and rule in err[0]


def test_a_finished_run_keeping_its_best_trains_on_from_its_last_policy(tmp_path):
    """trainer.keep=best: the run dir's final checkpoint holds the last policy, not the kept one
    its exports hold, so that training on ends like the longer run."""
    longer = tmp_path / "longer"
    proc = _train("trainer.keep=best", f"hydra.run.dir={longer}")
    assert proc.wait(timeout=300) == 0, proc.stderr.read()
    run_dir = tmp_path / "run"
    proc = _train("trainer.keep=best", "trainer.episodes=4", f"hydra.run.dir={run_dir}")
    assert proc.wait(timeout=300) == 0, proc.stderr.read()
    resumed = _train(
        "trainer.keep=best", f"trainer.resume={run_dir}", f"hydra.run.dir={tmp_path / 'r'}"
    )
    assert resumed.wait(timeout=300) == 0, resumed.stderr.read()
    kept = [
        json.loads((d / "metrics.json").read_text())["policy_episode"] for d in (run_dir, longer)
    ]
    assert kept[0] == kept[1]
    assert _result(run_dir) == _result(longer)
