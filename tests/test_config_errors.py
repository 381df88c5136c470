"""Every configuration mistake on the real scripts' command line is one stderr line
`rlsmc: error: <key>=<value>: <rule>`, exit code 2, and no run (or sweep) dir, including what
Hydra used to report itself in 7 to 90 lines; a key the entry point never reads is one warning
line and the run goes on; a diverged rollout's metrics print no numpy warning."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import warnings

import numpy as np
import pytest

from rlsmc.evaluation.metrics import full_metrics

from .conftest import CONF, ROOT

EXPERIMENTS = ", ".join(sorted(p.stem for p in (CONF / "exp").glob("*.yaml")))

BROKEN_YAML = "x0: [0.0, 0.0\nts: 0.1\n"  # an unclosed flow sequence: the parser stops at line 2

# name: (script, arguments, pieces of the one line: key=value and the rule)
CASES = {
    "unknown_key": (
        "train.py",
        ["+exp=smoke", "trainer.episodez=3"],
        ["trainer.episodez=3", "unknown key in trainer", "did you mean 'episodes'?"],
    ),
    "unknown_plant": (
        "train.py",
        ["+exp=smoke", "plant=foo"],
        ["plant=foo", "no such plant option", "available: chain3, duffing, inverted_pendulum"],
    ),
    "unknown_exp": (
        "evaluate.py",
        ["+exp=no_such_experiment"],
        ["+exp=no_such_experiment", "no such exp option", f"(available: {EXPERIMENTS})"],
    ),
    "yaml_syntax": (
        "train.py",
        ["--config-path", "{conf}", "+exp=smoke"],
        ["{conf}/env/default.yaml:2:3:", "expected ',' or ']'", "flow sequence"],
    ),
    "nan_train": (
        "train.py",
        ["+exp=smoke", "eval.x0=[nan,0]"],
        ["eval.x0=[nan, 0]", "every number must be finite"],
    ),
    "nan_evaluate": (
        "evaluate.py",
        ["eval.x0=[nan,0]"],
        ["eval.x0=[nan, 0]", "every number must be finite"],
    ),
    "inf_evaluate": ("evaluate.py", ["env.ts=inf"], ["env.ts=inf", "must be finite"]),
    "error_power_above_2": (
        "train.py",
        ["+exp=smoke", "env.error_power=3"],
        ["env.error_power=3", "must be <= 2"],
    ),
    "tiny_true_gain": (
        "train.py",
        ["+exp=smoke", "plant.truth.m=1e12"],
        ["plant.truth: g(0)=1e-12 with m=1e+12", "|g| must be > 1e-09"],
    ),
    "multirun_unknown_key": (
        "train.py",
        ["-m", "+exp=smoke", "trainer.episodez=3,4"],
        ["trainer.episodez=3", "did you mean 'episodes'?"],
    ),
    "multirun_unknown_option": (
        "evaluate.py",
        ["-m", "plant=duffing,foo"],
        ["plant=foo", "no such plant option", "available: chain3"],
    ),
    "population_zero": (
        "train.py",
        ["+exp=smoke", "trainer.population=0"],
        ["trainer.population=0", "must be an integer >= 1"],
    ),
    "population_value_not_per_agent": (
        "train.py",
        ["+exp=smoke", "trainer.population=2", "+trainer.population_values.env.horizon=[5,6]"],
        ["trainer.population_values.env.horizon", "not a per-agent setting"],
    ),
    "population_values_length": (
        "train.py",
        ["+exp=smoke", "trainer.population=2", "+trainer.population_values.env.q_u=[0]"],
        ["trainer.population_values.env.q_u=[0]", "must be a list of 2 numbers"],
    ),
    "policy_average_above_one": (
        "train.py",
        ["+exp=smoke", "trainer.policy_average=1.5"],
        ["trainer.policy_average=1.5", "<= 1"],
    ),
    "select_from_negative": (
        "train.py",
        ["+exp=smoke", "trainer.select_from=-1"],
        ["trainer.select_from=-1", ">= 0"],
    ),
    "population_bf16": (
        "train.py",
        ["+exp=smoke", "trainer.population=2", "optim.bf16_autocast=true"],
        ["optim.bf16_autocast=True", "not with populations"],
    ),
    "multirun_nan_in_every_job": (
        "train.py",
        ["-m", "+exp=smoke", "eval.x0=[nan,0]", "seed=0,1"],
        ["eval.x0=[nan, 0]", "every number must be finite", "in every job of the sweep"],
    ),
}
WARNING = (
    "train.py",
    ["+exp=smoke", "trainer.episodes=1", "eval.x0=[1,0]"],
    ["eval.x0=[1,0]", "train never reads it", "read by evaluate only"],
)
# A truth that grows like exp(61 t) under a divergence bound that lets it: its squares overflow.
DIVERGED = ("evaluate.py", ["plant.truth.k=-3000", "plant.truth.b=0", "env.divergence_bound=1e300"])


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """All the scripts at once (each pays the imports); name -> (exit code, stderr, out dirs)."""
    base = tmp_path_factory.mktemp("config_errors")
    conf = base / "conf"  # a copy of conf/ with one broken file; the real conf/ stays intact
    shutil.copytree(CONF, conf)
    (conf / "env" / "default.yaml").write_text(BROKEN_YAML)
    env = {**os.environ, "OMP_NUM_THREADS": "1", "HYDRA_FULL_ERROR": "0"}
    cases = {**CASES, "warning": WARNING, "diverged": (*DIVERGED, [])}
    procs = {}
    for name, (script, arguments, _) in cases.items():
        dirs = (base / name / "run", base / name / "sweep")
        cmd = [sys.executable, str(ROOT / "scripts" / script)]
        cmd += [a.format(conf=conf) for a in arguments]
        cmd += [f"hydra.run.dir={dirs[0]}", f"hydra.sweep.dir={dirs[1]}"]
        proc = subprocess.Popen(
            cmd, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        procs[name] = (proc, dirs)
    out = {}
    for name, (proc, dirs) in procs.items():
        _, stderr = proc.communicate(timeout=900)
        out[name] = (proc.returncode, stderr, dirs)
    return out, conf


@pytest.mark.parametrize("name", list(CASES))
def test_a_mistake_is_one_line_exit_2_and_nothing_written(runs, name):
    results, conf = runs
    code, stderr, dirs = results[name]
    lines = stderr.strip().splitlines()
    assert code == 2, stderr[-3000:]
    assert len(lines) == 1 and lines[0].startswith("rlsmc: error: "), stderr[-3000:]
    for piece in CASES[name][2]:
        assert piece.format(conf=conf) in lines[0], lines[0]
    assert not any(d.exists() for d in dirs)


def test_an_unread_setting_is_one_warning_and_the_run_goes_on(runs):
    code, stderr, (run_dir, _) = runs[0]["warning"]
    lines = stderr.strip().splitlines()
    assert code == 0, stderr[-3000:]
    assert len(lines) == 1 and lines[0].startswith("rlsmc: warning: "), stderr[-3000:]
    assert all(piece in lines[0] for piece in WARNING[2]), lines[0]
    assert (run_dir / "metrics.json").exists()


def test_a_diverged_rollout_prints_no_numpy_warning(runs):
    code, stderr, (run_dir, _) = runs[0]["diverged"]
    assert code == 0, stderr[-3000:]
    assert stderr.strip() == "", stderr[-3000:]
    assert (run_dir / "metrics.json").exists()


def test_metrics_of_an_overflowing_trajectory_are_inf_without_a_warning():
    n = 5
    t = np.arange(n + 1) * 0.1
    e = np.full((n + 1, 2), 1e300)  # squares overflow to inf
    u = np.full(n + 1, 1e300)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        m = full_metrics(t, e, e[:, 0], u, np.full(n, -np.inf), 0.1, e[:, 0], 0.05, 0.05)
    assert m["rms_e"] == [np.inf, np.inf] and m["ise_e1"] == np.inf and m["effort_u"] == np.inf
    assert m["iae_e1"] == pytest.approx(0.1 * n * 1e300)  # |e| itself does not overflow


@pytest.mark.parametrize(
    ("arguments", "key"),
    [
        (["+exp=smoke"], "hydra.run.dir"),
        (["-m", "+exp=smoke", "seed=0,1", "hydra/launcher=local"], "hydra.sweep.dir"),
    ],
    ids=["run", "multirun"],
)
def test_an_output_dir_that_cannot_be_made_is_one_line(tmp_path, arguments, key):
    """A run or sweep dir under a file: one line naming the key, the dir and why, exit 2, before
    any launcher starts (it was Hydra's mkdir traceback, exit 1)."""
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    folder = blocker / "out"
    cmd = [sys.executable, str(ROOT / "scripts" / "train.py"), *arguments, f"{key}={folder}"]
    env = {**os.environ, "HYDRA_FULL_ERROR": "0"}
    proc = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2, proc.stderr[-3000:]
    assert lines == [
        f"rlsmc: error: {key}={folder}: cannot be created ({blocker} is not a directory)"
    ]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]
