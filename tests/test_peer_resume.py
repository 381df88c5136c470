"""A Stable-Baselines3 peer's checkpoints (rlsmc/training/peer_checkpoint.py): checkpointing
leaves the run as it was, a peer run killed with SIGKILL and resumed ends exactly like the
uninterrupted one, a finished one trained on ends like the longer run (TD3 and SAC: SAC's
entropy coefficient and its optimizer travel too), and a resume that cannot fit is one line."""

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

from rlsmc.runtime.errors import ConfigError
from rlsmc.training.peer_checkpoint import FILENAME

from .conftest import ROOT, compose_config

pytest.importorskip("stable_baselines3")  # the bench extra

# Box starts: the env's generator draws every episode's start, so its state must travel too.
# 2 copies × 10-sample episodes; SB3 learns from sample 100 on (its learning_starts).
BASE = [
    "+exp=smoke",
    "env.x0_low=[-2,-2]",
    "env.x0_high=[2,2]",
    "env.batch_size=2",
    "trainer.keep=best",
    "logger.figures=false",
]
COMPARED = (
    "final",
    "episode_returns",
    "episodes_to_threshold",
    "policy_episode",
    "episodes",
    "env_steps",
    "diverged_episodes",
    "seed",
)


def _train(run_dir: Path, *overrides: str) -> dict:
    from rlsmc.training.peers import train_peer

    metrics = train_peer(compose_config("train_peer", [*BASE, *overrides], run_dir))
    return {k: metrics[k] for k in COMPARED}


def _result(run_dir: Path) -> dict:
    metrics = json.loads((run_dir / "metrics.json").read_text())
    return {k: metrics[k] for k in COMPARED}


def test_checkpointing_leaves_the_run_unchanged(tmp_path):
    """SB3 learning in chunks between checkpoints is its single learn call."""
    whole = _train(tmp_path / "whole", "trainer.episodes=20", "trainer.checkpoint_every=0")
    chunked = _train(tmp_path / "chunked", "trainer.episodes=20", "trainer.checkpoint_every=3")
    assert chunked == whole
    assert not (tmp_path / "whole" / FILENAME).exists()
    state = torch.load(tmp_path / "chunked" / FILENAME, weights_only=True)  # plain data
    assert state["sb3"]["num_timesteps"] == 200  # the last policy's: written at the end


@pytest.mark.parametrize("algo", ["td3", "sac"])
def test_a_finished_run_trained_on_ends_like_the_longer_run(tmp_path, algo):
    """trainer.episodes may grow on resume, and the run goes on from its last policy (not the
    kept one, trainer.keep=best) into its own dir, which then records the larger budget."""
    longer = _train(tmp_path / "longer", f"peer={algo}", "trainer.episodes=24")
    run_dir = tmp_path / "run"
    _train(run_dir, f"peer={algo}", "trainer.episodes=12")
    resumed = _train(
        tmp_path / "elsewhere", f"peer={algo}", "trainer.episodes=24", f"trainer.resume={run_dir}"
    )
    assert resumed == longer == _result(run_dir)
    assert longer["policy_episode"] < 24  # the kept policy is not the last one
    assert not (tmp_path / "elsewhere" / "metrics.json").exists()


def test_resume_records_the_budget_in_the_run_dir(tmp_path):
    run_dir = tmp_path / "run"
    (run_dir / ".hydra").mkdir(parents=True)
    cfg = compose_config("train_peer", [*BASE, "trainer.episodes=6"], run_dir)
    OmegaConf.save(cfg, run_dir / ".hydra" / "config.yaml")
    OmegaConf.save(OmegaConf.create(["trainer.episodes=6"]), run_dir / ".hydra" / "overrides.yaml")
    _train(run_dir, "trainer.episodes=6")
    _train(tmp_path / "r", "trainer.episodes=8", f"trainer.resume={run_dir}")
    assert OmegaConf.load(run_dir / ".hydra" / "config.yaml").trainer.episodes == 8
    overrides = [str(o) for o in OmegaConf.load(run_dir / ".hydra" / "overrides.yaml")]
    assert overrides == ["trainer.episodes=8"]


SCRIPT = [*BASE, "trainer.episodes=60", "trainer.checkpoint_every=4", "trainer.eval_every=4"]


def _script(*args: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, str(ROOT / "scripts" / "train_peer.py"), *SCRIPT, *args],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )


def _checkpointed_midway(run_dir: Path) -> bool:
    try:
        state = torch.load(run_dir / FILENAME, weights_only=True)
    except (OSError, RuntimeError, EOFError):
        return False
    return 100 < state["sb3"]["num_timesteps"] < 600  # past SB3's warm-up, before the end


def test_sigkill_then_resume_matches_uninterrupted(tmp_path):
    ref = tmp_path / "ref"
    proc = _script(f"hydra.run.dir={ref}")
    assert proc.wait(timeout=300) == 0, proc.stderr.read()
    run_dir = tmp_path / "run"
    proc = _script(f"hydra.run.dir={run_dir}")
    deadline = time.time() + 240
    while not _checkpointed_midway(run_dir) and time.time() < deadline and proc.poll() is None:
        time.sleep(0.02)
    time.sleep(0.3)  # into the next chunk: its half-done steps are lost with the process
    killed = proc.poll() is None
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert killed and not (run_dir / "metrics.json").exists()
    resumed = _script(f"trainer.resume={run_dir}", f"hydra.run.dir={tmp_path / 'r'}")
    assert resumed.wait(timeout=300) == 0, resumed.stderr.read()
    assert _result(run_dir) == _result(ref)


def test_a_resume_that_cannot_fit_is_one_config_error(tmp_path):
    with pytest.raises(ConfigError, match=rf"^trainer.resume={tmp_path}: no {FILENAME}"):
        _train(tmp_path / "r", f"trainer.resume={tmp_path}")
    run_dir = tmp_path / "run"
    _train(run_dir, "trainer.episodes=12")
    with pytest.raises(ConfigError, match=r"^peer.algo='sac': differs from the checkpoint's"):
        _train(tmp_path / "r", "peer=sac", "trainer.episodes=12", f"trainer.resume={run_dir}")
    with pytest.raises(ConfigError, match=r"^trainer.episodes=6: below the checkpoint's 12"):
        _train(tmp_path / "r", "trainer.episodes=6", f"trainer.resume={run_dir}")
    state = torch.load(run_dir / FILENAME, weights_only=True)
    state["replay"]["arrays"]["actions"] = torch.zeros(3, 7)
    torch.save(state, run_dir / FILENAME)
    with pytest.raises(ConfigError, match=rf"^trainer.resume={run_dir}: corrupt {FILENAME}"):
        _train(tmp_path / "r", "trainer.episodes=12", f"trainer.resume={run_dir}")


def test_the_dummy_vec_env_does_not_checkpoint(tmp_path):
    with pytest.raises(ConfigError, match=r"^peer.vec_env=dummy: a peer run checkpoints"):
        _train(tmp_path / "run", "peer.vec_env=dummy", "trainer.checkpoint_every=2")
    assert not (tmp_path / "run" / "metrics.json").exists()
