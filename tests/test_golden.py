"""Behaviour unchanged across refactors: a `+exp=smoke` run (and, slow, a 5-episode `+exp=paper`
run) gives the very returns, losses and weights recorded from the code before the layered
restructure (tests/data/golden_*.json, written by `python tests/test_golden.py <run dir>`).

The numbers are exact on the machine type they were recorded on (float kernels may differ in the
last bits on another CPU); a deliberate change of behaviour rewrites the files, in its own commit.
"""

from __future__ import annotations

import hashlib
import json
import subprocess
import sys
from pathlib import Path

import pytest
import torch

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(__file__).resolve().parent / "data"


def capture(run: Path) -> dict:
    """Returns, per-episode losses (TensorBoard) and every weight of the run's loss module."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    metrics = json.loads((run / "metrics.json").read_text())
    ckpt = torch.load(run / "checkpoint.pt", map_location="cpu", weights_only=True)
    digest, sums = hashlib.sha256(), {}
    for key, value in sorted(ckpt["loss"].items()):
        if torch.is_tensor(value) and value.is_floating_point():
            digest.update(key.encode())
            digest.update(value.detach().contiguous().numpy().tobytes())
            sums[key] = float(value.double().sum())
    events = EventAccumulator(str(run / "tb"), size_guidance={"scalars": 0})
    events.Reload()
    losses = {
        tag: [e.value for e in events.Scalars(tag)]
        for tag in events.Tags()["scalars"]
        if tag.startswith("train/loss")
    }
    return {
        "returns": metrics["episode_returns"],
        "losses": losses,
        "weights_sha256": digest.hexdigest(),
        "weight_sums": sums,
        "final_rms": {name: m["rms_e"] for name, m in metrics["final"].items()},
    }


def _train(tmp_path: Path, *overrides: str) -> Path:
    run = tmp_path / "run"
    cmd = [sys.executable, "scripts/train.py", *overrides, f"hydra.run.dir={run}"]
    subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True)
    return run


def _check(got: dict, name: str) -> None:
    want = json.loads((DATA / f"golden_{name}.json").read_text())
    assert got["returns"] == want["returns"]
    assert got["losses"] == want["losses"]
    assert got["weight_sums"] == want["weight_sums"]
    assert got["weights_sha256"] == want["weights_sha256"]
    assert got["final_rms"] == want["final_rms"]


def test_smoke_run_is_bit_identical_to_the_recorded_one(tmp_path):
    _check(capture(_train(tmp_path, "+exp=smoke", "trainer.progress=false")), "smoke")


@pytest.mark.slow
def test_paper_5_episodes_is_bit_identical_to_the_recorded_one(tmp_path):
    run = _train(tmp_path, "+exp=paper", "trainer.episodes=5", "trainer.progress=false")
    _check(capture(run), "paper5")


if __name__ == "__main__":
    print(json.dumps(capture(Path(sys.argv[1])), indent=1))
