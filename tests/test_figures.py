"""scripts/figures.py and the figures written after training: real PNGs, and robustness numbers
checked against facts (no mismatch ⇒ e ≡ 0 under the nominal law; one batched grid rollout
equals the per-start rollouts)."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import matplotlib.image
import numpy as np
import pytest
from omegaconf import OmegaConf

from rlsmc.evaluation.rollout import evaluate_start, make_tolerances, zero_policy
from rlsmc.reporting.figures import main
from rlsmc.sim.physics import make_loop, make_physics
from rlsmc.training.trainer import train

from .conftest import ROOT, compose_config
from .test_train import TINY

PNG = b"\x89PNG\r\n\x1a\n"
SMALL = ["figures.grid.points=3", "figures.mismatch_scales=[0.0,1.0]", "eval.horizon=20"]
MODEL_BASED = {
    "closed_loop_train_start",
    "closed_loop_generalisation",
    "robustness_grid",
    "robustness_mismatch",
}


def assert_png(path):
    data = path.read_bytes()
    assert data[:8] == PNG and len(data) > 5000, path
    img = matplotlib.image.imread(path)
    assert img.ndim == 3 and img.shape[0] > 100 and img.shape[1] > 100
    assert img[..., :3].std() > 0.01  # something is drawn


def make_run(tmp_path, name: str, *overrides: str):
    """A run dir as Hydra leaves it (.hydra/config.yaml), without running the script."""
    cfg = compose_config(name, ["+exp=paper", *overrides], tmp_path / "run")
    run = tmp_path / "run"
    (run / ".hydra").mkdir(parents=True)
    OmegaConf.save(cfg, run / ".hydra" / "config.yaml")
    return run, cfg


@pytest.mark.parametrize("controller", ["nominal", "super_twisting"])
def test_figures_of_a_model_based_controller(tmp_path, controller, capsys):
    run, cfg = make_run(tmp_path, "evaluate", f"controller={controller}", *SMALL)
    assert main([str(run)]) == 0
    written = capsys.readouterr().out.split()
    names = {p.stem for p in (run / "figures").glob("*.png")}
    assert names == MODEL_BASED  # no returns: nothing was trained
    for name in names:
        assert_png(run / "figures" / f"{name}.png")
        assert str(run / "figures" / f"{name}.png") in written
    data = json.loads((run / "figures" / "robustness.json").read_text())
    assert data["controller"] == controller and data["mismatch"]["scales"] == [0.0, 1.0]
    assert data["grid"]["x1"] == [-3.0, 0.0, 3.0] and data["grid"]["x2"] == [-3.0, 0.0, 3.0]
    grid = np.array(data["grid"]["rms_e1"])
    assert grid.shape == (3, 3) and np.isfinite(grid).all()
    at_zero = [v[0] for v in data["mismatch"]["rms_e1"].values()]
    if controller == "nominal":
        # s = 0: the truth is the model and x̂0 = x0, so e ≡ 0 exactly under the nominal law
        assert at_zero == [0.0, 0.0]
        assert all(v[1] > 0 for v in data["mismatch"]["rms_e1"].values())  # s = 1: it shows
        assert data["mismatch"]["rms_e1"]["generalisation"][1] > 0.1
    # One batched grid rollout = the per-start rollouts: cell (x2 = -3, x1 = 3) on its own.
    loop = make_loop(cfg, make_physics(cfg), law=controller)
    _, m = evaluate_start(
        loop, zero_policy, cfg.env, [3.0, -3.0], None, 20, make_tolerances(cfg.eval)
    )
    assert grid[0, 2] == pytest.approx(m["rms_e"][0], rel=1e-10, abs=1e-14)


def test_training_writes_figures_and_figures_py_redraws_them(tmp_path, capsys):
    cfg = compose_config("train", ["+exp=smoke", *TINY, "figures.write=true", *SMALL[:2]])
    cfg.paths.output_dir = str(tmp_path / "a")
    metrics = train(cfg)
    run = tmp_path / "a"
    names = {p.stem for p in (run / "figures").glob("*.png")}
    assert names == MODEL_BASED | {"returns"}
    for name in names:
        assert_png(run / "figures" / f"{name}.png")
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    acc = EventAccumulator(str(run / "tb"))
    acc.Reload()
    assert {f"figures/{n}" for n in names} <= set(acc.Tags()["images"])
    # The same run redrawn by scripts/figures.py with its exported policy, and a second seed's
    # copy for the mean ± std band of Fig. 5.
    (run / ".hydra").mkdir()
    OmegaConf.save(cfg, run / ".hydra" / "config.yaml")
    shutil.rmtree(run / "figures")
    shutil.copytree(run, tmp_path / "b")
    assert main([str(run), str(tmp_path / "b"), "--out", str(tmp_path)]) == 0
    capsys.readouterr()
    assert {p.stem for p in (run / "figures").glob("*.png")} == names
    assert_png(tmp_path / "returns_mean_std.png")
    data = json.loads((run / "figures" / "robustness.json").read_text())
    assert data["controller"] == "policy" and data["law"] == "nominal"
    assert len(metrics["episode_returns"]) == 2


def test_figures_script_rejects_a_non_run_dir(tmp_path):
    proc = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "figures.py"), str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        f"rlsmc: error: {tmp_path}: no .hydra/config.yaml there (not a run dir)"
    ]


def test_grid_and_sweep_settings_are_checked(tmp_path, capsys):
    run, _ = make_run(tmp_path, "evaluate", "figures.grid.points=1")
    assert main([str(run)]) == 2
    assert capsys.readouterr().err.strip() == (
        "rlsmc: error: figures.grid.points=1: must be an integer >= 2"
    )
    assert not (run / "figures").exists()


def test_mismatch_sweep_in_one_rollout_equals_a_rollout_per_scale():
    """Under the nominal law the sweep's (scale, start) copies share one rollout with per-copy
    truths; each equals the rollout of a loop built for that scale (plant.mismatch = s)."""
    import copy

    import torch
    from omegaconf import open_dict

    from rlsmc.evaluation.metrics import rms
    from rlsmc.evaluation.robustness import rms_e1_vs_mismatch
    from rlsmc.evaluation.rollout import rollout_batch

    cfg = compose_config("train", ["+exp=paper", "env.horizon=20"])
    starts = {"a": [0.0, 0.0], "b": [1.5, -1.0]}
    scales = [0.0, 0.6, 1.4]

    def policy(obs):  # any state feedback that is not zero
        return 0.3 * torch.tanh(obs[:, 0]) - 0.1 * obs[:, 1]

    got = rms_e1_vs_mismatch(cfg, "nominal", policy, scales, starts)
    for i, s in enumerate(scales):
        scaled = copy.deepcopy(cfg)
        with open_dict(scaled):
            scaled.plant.mismatch = s
        loop = make_loop(scaled, make_physics(scaled))
        x0 = torch.tensor(list(starts.values()), dtype=loop.dtype)
        traj = rollout_batch(loop, policy, x0, None, 20, cfg.env)
        want = rms(traj["e"][:, 1:, 0].numpy(), axis=1)
        for j, name in enumerate(starts):
            assert got[name][i] == pytest.approx(float(want[j]), rel=1e-12, abs=1e-15)
    assert got["b"][0] != got["b"][2]  # the scales change the plant
