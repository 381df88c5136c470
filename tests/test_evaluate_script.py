"""scripts/evaluate.py end to end: the files it writes, checked against the CSV by hand, and
one-line config errors that leave no run dir. The runs go in parallel, one process each."""

from __future__ import annotations

import csv
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
HEADER = "t,x1,x2,xhat1,xhat2,ref,e1,e2,sigma,sigma_hat,u_hat,u1,u"
METRIC_KEYS = {"rms_e", "rms_track", "iae_e1", "itae_e1", "max_abs_e1", "tv_u", "effort_u"}
METRIC_KEYS |= {"return", "ts", "substeps", "integrator", "x0", "xhat0"}
RUNS = {
    "nominal": ["controller=nominal"],
    "oracle": ["controller=oracle"],
    "bad_surface": ["smc.surface=[1,-1]"],
    "bad_mass": ["plant.model.m=-1"],
    "bad_controller": ["controller=bogus"],
}
BAD_KEYS = {
    "bad_surface": "smc.surface",
    "bad_mass": "plant.model.m",
    "bad_controller": "controller",
}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Start every run at once, then collect (returncode, stdout, stderr, run_dir) per name."""
    base = tmp_path_factory.mktemp("evaluate")
    env = {**os.environ, "OMP_NUM_THREADS": "1", "HYDRA_FULL_ERROR": "0"}
    procs = {}
    for name, overrides in RUNS.items():
        run_dir = base / name / "x"
        cmd = [sys.executable, "scripts/evaluate.py", "+exp=paper", *overrides]
        cmd.append(f"hydra.run.dir={run_dir}")
        proc = subprocess.Popen(
            cmd, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        procs[name] = (proc, run_dir)
    out = {}
    for name, (proc, run_dir) in procs.items():
        stdout, stderr = proc.communicate(timeout=120)
        out[name] = (proc.returncode, stdout, stderr, run_dir)
    return out


def load(run_dir: Path) -> tuple[dict[str, np.ndarray], dict]:
    with open(run_dir / "trajectory.csv") as fh:
        rows = list(csv.reader(fh))
    assert ",".join(rows[0]) == HEADER
    data = np.array([[float(v) for v in row] for row in rows[1:]])
    cols = {name: data[:, i] for i, name in enumerate(rows[0])}
    return cols, json.loads((run_dir / "metrics.json").read_text())


@pytest.mark.parametrize("name", ["nominal", "oracle"])
def test_trajectory_csv(runs, name):
    code, _, stderr, run_dir = runs[name]
    assert code == 0, stderr
    c, _ = load(run_dir)
    assert len(c["t"]) == 71  # N = 70 samples after the initial one
    t = c["t"]
    assert np.allclose(t, 0.1 * np.arange(71), atol=1e-12, rtol=0)
    assert np.allclose(c["ref"], np.sin(t) - 1, atol=1e-12, rtol=0)
    assert np.allclose(c["e1"], c["x1"] - c["xhat1"], atol=1e-15, rtol=0)
    assert np.allclose(c["e2"], c["x2"] - c["xhat2"], atol=1e-15, rtol=0)
    assert np.allclose(c["u"], c["u_hat"] + c["u1"], atol=1e-12, rtol=0)
    assert np.allclose(c["sigma"], c["e1"] + c["e2"], atol=1e-12, rtol=0)  # a = [1, 1]
    sigma_hat = (c["xhat1"] - c["ref"]) + (c["xhat2"] - np.cos(t))
    assert np.allclose(c["sigma_hat"], sigma_hat, atol=1e-12, rtol=0)
    assert c["x1"][0] == c["x2"][0] == c["xhat1"][0] == c["xhat2"][0] == 0.0  # x0 = x̂0 = [0, 0]
    if name == "nominal":
        assert np.all(c["u1"] == 0.0)


@pytest.mark.parametrize("name", ["nominal", "oracle"])
def test_metrics_json_matches_the_csv(runs, name):
    code, _, stderr, run_dir = runs[name]
    assert code == 0, stderr
    c, m = load(run_dir)
    assert METRIC_KEYS <= set(m)
    e1, e2, t, u = c["e1"], c["e2"], c["t"], c["u"]
    ts = 0.1
    assert len(m["rms_e"]) == 2
    assert m["rms_e"][0] == pytest.approx(math.sqrt(np.mean(e1[1:] ** 2)), rel=1e-9, abs=1e-15)
    assert m["rms_e"][1] == pytest.approx(math.sqrt(np.mean(e2[1:] ** 2)), rel=1e-9, abs=1e-15)
    track = c["x1"] - c["ref"]
    assert m["rms_track"] == pytest.approx(math.sqrt(np.mean(track[1:] ** 2)), rel=1e-9)
    assert m["iae_e1"] == pytest.approx(ts * np.abs(e1[1:]).sum(), rel=1e-9, abs=1e-15)
    assert m["itae_e1"] == pytest.approx(ts * (t[1:] * np.abs(e1[1:])).sum(), rel=1e-9, abs=1e-15)
    assert m["max_abs_e1"] == pytest.approx(np.abs(e1).max(), rel=1e-12, abs=1e-15)
    assert m["tv_u"] == pytest.approx(np.abs(np.diff(u)).sum(), rel=1e-9)
    assert m["effort_u"] == pytest.approx(ts * (u[:-1] ** 2).sum(), rel=1e-9)
    # reward −e1² − e2² at the next sample (q = [1, 1], q_u = 0), γ = 1
    assert m["return"] == pytest.approx(-(e1[1:] ** 2 + e2[1:] ** 2).sum(), rel=1e-9, abs=1e-15)
    assert (m["ts"], m["substeps"], m["integrator"]) == (0.1, 10, "rk4")
    assert m["x0"] == [0.0, 0.0] and m["xhat0"] == [0.0, 0.0]
    assert m["controller"] == name


def test_oracle_beats_nominal(runs):
    """The mismatch shows under the nominal law; the oracle keeps e in an O(h) band."""
    _, nominal = load(runs["nominal"][3])
    _, oracle = load(runs["oracle"][3])
    assert nominal["max_abs_e1"] > 0.5
    assert oracle["max_abs_e1"] < 0.05
    assert oracle["rms_e"][0] < 0.05 * nominal["rms_e"][0]


@pytest.mark.parametrize("name", list(BAD_KEYS))
def test_config_error_is_one_line_and_leaves_no_run_dir(runs, name):
    code, _, stderr, run_dir = runs[name]
    assert code != 0
    lines = stderr.strip().splitlines()
    assert len(lines) == 1, stderr
    assert BAD_KEYS[name] in lines[0]
    assert "Traceback" not in stderr
    assert not run_dir.exists()
