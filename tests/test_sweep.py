"""A sweep job that fails does not stop the others: it leaves failure.json in its own dir, the
next job still trains, and the multirun exits 1 at the end, naming the failed job."""

from __future__ import annotations

import json
import subprocess
import sys

from .conftest import ROOT


def test_a_failed_job_is_recorded_and_the_sweep_goes_on(tmp_path):
    sweep = tmp_path / "sweep"
    proc = subprocess.run(
        [
            sys.executable,
            str(ROOT / "scripts" / "train.py"),
            "-m",
            "+exp=smoke",
            "env.horizon=-1,10",  # job 0 is invalid, job 1 is fine
            "trainer.episodes=1",
            "logger.figures=false",
            f"hydra.sweep.dir={sweep}",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 1, proc.stderr[-3000:]
    (bad,) = sweep.glob("0_*")
    (good,) = sweep.glob("1_*")

    failure = json.loads((bad / "failure.json").read_text())
    assert failure["error"] == "ConfigError" and failure["config_error"] is True
    assert failure["message"] == "env.horizon=-1: must be an integer >= 1"
    assert "env.horizon=-1" in failure["overrides"] and failure["job_num"] == 0
    assert failure["traceback"].startswith("Traceback")
    assert "ConfigError: env.horizon=-1" in failure["traceback"]
    assert not (bad / "metrics.json").exists() and not (bad / "checkpoint.pt").exists()

    metrics = json.loads((good / "metrics.json").read_text())
    assert metrics["episodes"] == 1 and metrics["env_steps"] == 10
    assert not (good / "failure.json").exists()

    lines = proc.stderr.strip().splitlines()
    assert lines[-1] == (
        f"rlsmc: error: sweep job {bad} failed: env.horizon=-1: must be an integer >= 1"
    )
