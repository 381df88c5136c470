"""Real multiruns of +exp=smoke under the joblib and submitit_local launchers (2 values of q_u x
2 seeds), report.py on the result, what each job dir holds, a failing job under joblib, and
(slow) the Ray launcher against a local Ray instance."""

from __future__ import annotations

import csv
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
import yaml

from .conftest import ROOT

# Jobs run at niceness 10 (not more: inside an already nice'd pytest they inherit its niceness).
NICE = ["nice", "-n", "10"] if shutil.which("nice") and os.nice(0) < 10 else []
TINY = [
    "trainer.episodes=2",
    "trainer.eval_every=0",
    "trainer.checkpoint_every=0",
    "trainer.progress=false",
    "logger.figures=false",
]
GRID = ["env.q_u=0,0.1", "seed=0,1"]


def train(*args: str, env: dict | None = None, timeout: int = 1200) -> subprocess.CompletedProcess:
    cmd = [*NICE, sys.executable, str(ROOT / "scripts" / "train.py"), "-m", "+exp=smoke", *args]
    return subprocess.run(
        cmd, cwd=ROOT, capture_output=True, text=True, timeout=timeout, env=env or os.environ.copy()
    )


def jobs(sweep: Path) -> dict[tuple[float, int], Path]:
    """Job dirs by (q_u, seed), read from each job's own .hydra/config.yaml."""
    found = {}
    for hydra in sweep.glob("*/.hydra"):
        cfg = yaml.safe_load((hydra / "config.yaml").read_text())
        found[(float(cfg["env"]["q_u"]), int(cfg["seed"]))] = hydra.parent
    return found


def report(sweep: Path) -> list[dict]:
    proc = subprocess.run(
        [*NICE, sys.executable, str(ROOT / "scripts" / "report.py"), str(sweep)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    with open(sweep / "report.csv") as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def joblib_sweep(tmp_path_factory) -> Path:
    sweep = tmp_path_factory.mktemp("joblib") / "sweep"
    proc = train(
        *GRID, *TINY, "hydra/launcher=local", "hydra.launcher.n_jobs=2", f"hydra.sweep.dir={sweep}"
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    return sweep


@pytest.fixture(scope="module")
def submitit_sweep(tmp_path_factory) -> Path:
    sweep = tmp_path_factory.mktemp("submitit") / "sweep"
    proc = train(*GRID, *TINY, "hydra/launcher=submitit_local", f"hydra.sweep.dir={sweep}")
    assert proc.returncode == 0, proc.stderr[-3000:]
    return sweep


def _check_sweep_and_report(sweep: Path) -> None:
    found = jobs(sweep)
    assert sorted(found) == [(0.0, 0), (0.0, 1), (0.1, 0), (0.1, 1)]
    for (_, seed), job in found.items():
        metrics = json.loads((job / "metrics.json").read_text())
        assert metrics["seed"] == seed and metrics["episodes"] == 2  # the budget reached each job
    rows = report(sweep)
    rest = "logger.figures=False trainer.checkpoint_every=0 trainer.episodes=2 trainer.eval_every=0"
    assert sorted(r["configuration"] for r in rows) == [  # seed and trainer.progress left out
        f"train: +exp=smoke env.q_u=0 {rest}",
        f"train: +exp=smoke env.q_u=0.1 {rest}",
    ]
    assert [r["runs"] for r in rows] == ["2", "2"]
    assert all(r["rms_e1/train_start_n"] == "2" for r in rows)
    assert "## Failed runs (0)" in (sweep / "report.md").read_text()


def test_joblib_multirun_and_report(joblib_sweep):
    _check_sweep_and_report(joblib_sweep)


def test_submitit_local_multirun_and_report(submitit_sweep):
    _check_sweep_and_report(submitit_sweep)
    assert list((submitit_sweep / ".submitit").glob("*/*_log.out"))  # submitit's own job logs


def test_a_job_gives_the_same_result_under_either_launcher(joblib_sweep, submitit_sweep):
    a, b = jobs(joblib_sweep), jobs(submitit_sweep)
    for key in a:
        ma = json.loads((a[key] / "metrics.json").read_text())
        mb = json.loads((b[key] / "metrics.json").read_text())
        assert ma["episode_returns"] == mb["episode_returns"]
        assert ma["final"] == mb["final"]


def test_each_job_dir_holds_what_reproduces_it(joblib_sweep):
    head = subprocess.run(
        ["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True, text=True
    ).stdout.strip()
    for (q_u, seed), job in jobs(joblib_sweep).items():
        overrides = yaml.safe_load((job / ".hydra" / "overrides.yaml").read_text())
        assert f"seed={seed}" in overrides and f"env.q_u={q_u:g}" in overrides
        resolved = yaml.safe_load((job / "config.resolved.yaml").read_text())
        assert resolved["seed"] == seed and resolved["env"]["q_u"] == q_u
        assert resolved["eval"]["horizon"] == resolved["env"]["horizon"] == 10  # resolved
        versions = json.loads((job / "versions.json").read_text())
        assert versions["seed"] == seed
        assert versions["git"]["commit"] == head and isinstance(versions["git"]["dirty"], bool)


def test_tensorboard_hparams_name_the_swept_values(joblib_sweep):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator
    from tensorboard.plugins.hparams import plugin_data_pb2

    for (q_u, seed), job in jobs(joblib_sweep).items():
        acc = EventAccumulator(str(job / "tb"))
        acc.Reload()
        content = acc.PluginTagToContent("hparams")["_hparams_/session_start_info"]
        info = plugin_data_pb2.HParamsPluginData.FromString(content).session_start_info
        hparams = {
            k: v.string_value if v.HasField("string_value") else v.number_value
            for k, v in info.hparams.items()
        }
        assert hparams == {
            "seed": seed,
            "exp": "smoke",
            "env.q_u": q_u,
            "trainer.episodes": 2,
            "trainer.eval_every": 0,
            "trainer.checkpoint_every": 0,
        }  # trainer.progress and logger.* do not change the result: left out
        metrics = json.loads((job / "metrics.json").read_text())
        (rms,) = acc.Scalars("hparam/rms_e1")
        assert rms.value == pytest.approx(metrics["final"]["train_start"]["rms_e"][0], rel=1e-6)
        (ret,) = acc.Scalars("hparam/mean_return_last10")
        returns = metrics["episode_returns"]
        assert ret.value == pytest.approx(sum(returns) / len(returns), rel=1e-6)  # 2 episodes


def test_a_failed_job_under_joblib_fails_alone_and_is_reported(tmp_path):
    sweep = tmp_path / "sweep"
    proc = train(
        "env.horizon=-1,10",  # job 0 is invalid, job 1 is fine
        *TINY,
        "hydra/launcher=local",
        "hydra.launcher.n_jobs=2",
        f"hydra.sweep.dir={sweep}",
    )
    assert proc.returncode == 1, proc.stderr[-3000:]
    (bad,) = sweep.glob("0_*")
    (good,) = sweep.glob("1_*")
    failure = json.loads((bad / "failure.json").read_text())
    assert failure["message"] == "env.horizon=-1: must be an integer >= 1"
    assert failure["job_num"] == 0 and failure["seed"] == 0
    # the config check runs before anything is written: only failure.json (what the sweep reports)
    assert not (bad / "versions.json").exists() and not (bad / "metrics.json").exists()
    assert json.loads((good / "metrics.json").read_text())["env_steps"] == 2 * 10
    assert proc.stderr.strip().splitlines()[-1] == (
        f"rlsmc: error: sweep job {bad} failed: env.horizon=-1: must be an integer >= 1"
    )
    rows = report(sweep)
    assert [r["runs"] for r in rows] == ["1"]
    text = (sweep / "report.md").read_text()
    assert "## Failed runs (1)" in text and f"`{bad.name}`: ConfigError: env.horizon=-1" in text


@pytest.mark.slow
def test_ray_local_multirun_and_report():
    pytest.importorskip("hydra_plugins.hydra_ray_launcher.ray_launcher")
    # Ray's socket paths must stay short (AF_UNIX limit): a temp dir directly under /tmp.
    ray_tmp = tempfile.mkdtemp(prefix="ray", dir="/tmp" if os.path.isdir("/tmp") else None)
    sweep = Path(ray_tmp) / "sweep"
    # RAY_worker_niceness: Ray's workers add 15 to their niceness, starved on a busy machine.
    env = os.environ | {
        "RAY_TMPDIR": ray_tmp,
        "RAY_USAGE_STATS_ENABLED": "0",
        "RAY_DEDUP_LOGS": "0",
        "RAY_worker_niceness": "0",
    }
    try:
        proc = train(
            *GRID,
            *TINY,
            "hydra/launcher=ray_local",
            "++hydra.launcher.ray.init.num_cpus=2",
            f"++hydra.launcher.ray.init._temp_dir={ray_tmp}",
            f"hydra.sweep.dir={sweep}",
            env=env,
            timeout=600,
        )
        assert proc.returncode == 0, proc.stderr[-3000:]
        _check_sweep_and_report(sweep)
    finally:
        shutil.rmtree(ray_tmp, ignore_errors=True)
