"""The ablation experiments (conf/exp/ablate_*.yaml) expand, through Hydra's basic sweeper, to the
grids issue 5 names, over seeds 0, 1, 2, each job being paper_improved with only the swept key
changed; a budget given on the command line reaches every job; run dirs are named by the swept
values. And the Optuna search config composes onto real keys and runs."""

from __future__ import annotations

import itertools
import json
import os
import shutil
import subprocess
import sys

import pytest
import yaml
from hydra import compose, initialize_config_dir
from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
from hydra.core.override_parser.overrides_parser import OverridesParser
from omegaconf import OmegaConf, open_dict

from rlsmc.runtime.hparams import flat_config as _flat

from .conftest import CONF, ROOT

# From the issue's text: q_u in {0, 0.01, 0.1, 1}, tanh vs sigmoid, mismatch scale in
# {0, 0.25, 0.5, 1, 1.5}, per-step vs return reading of the termination bound.
ABLATIONS = {
    "ablate_qu": ("env.q_u", [0.0, 0.01, 0.1, 1.0], "q_u"),
    "ablate_squash": ("actor.squash", ["tanh", "sigmoid"], "squash"),
    "ablate_mismatch": ("plant.mismatch", [0.0, 0.25, 0.5, 1.0, 1.5], "mismatch"),
    "ablate_bound": ("env.bound_on", ["step", "return"], "bound_on"),
}
SEEDS = [0, 1, 2]
BUDGET = "trainer.episodes=20"


def _compose(overrides: list[str], hydra: bool = False):
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = compose("train", overrides=overrides, return_hydra_config=hydra)
    with open_dict(cfg):
        cfg.paths.output_dir = "/nonexistent-run-dir"  # ${hydra:...} outside a run
    return cfg


def expand(exp: str, command_line: list[str]) -> list[list[str]]:
    """The jobs' overrides, as BasicSweeper.sweep builds them: the config's sweeper params,
    then the command line's overrides."""
    cfg = _compose([f"+exp={exp}"], hydra=True)
    params = [f"{k}={v}" for k, v in cfg.hydra.sweeper.params.items()]
    parsed = OverridesParser.create().parse_overrides([*params, *command_line])
    (batch,) = BasicSweeper.split_arguments(parsed, None)
    return batch


@pytest.mark.parametrize("exp", sorted(ABLATIONS))
def test_ablation_expands_to_the_issue_grid_on_paper_improved(exp):
    key, values, _ = ABLATIONS[exp]
    base = _flat(_compose(["+exp=paper_improved", BUDGET]))
    seen = []
    for job in expand(exp, [BUDGET]):
        cfg = _compose([f"+exp={exp}", *job])
        flat = _flat(cfg)
        seen.append((flat[key], flat["seed"]))
        assert flat["trainer.episodes"] == 20
        differ = {k for k in base if base[k] != flat.get(k)} | (flat.keys() - base.keys())
        assert differ <= {key, "seed", "tags"}, differ
    assert sorted(seen) == sorted(itertools.product(values, SEEDS))
    assert len(seen) == len(values) * len(SEEDS)  # each grid point once


def test_a_command_line_sweep_replaces_the_files_seeds():
    jobs = expand("ablate_qu", ["seed=0,1,2,3,4"])
    assert sorted(tuple(j) for j in jobs) == sorted(
        (f"env.q_u={q}", f"seed={s}") for q in ("0", "0.01", "0.1", "1") for s in range(5)
    )


@pytest.mark.parametrize("exp", sorted(ABLATIONS))
def test_ablation_run_dirs_are_named_by_the_swept_values(exp):
    _, values, label = ABLATIONS[exp]
    job = expand(exp, [])[-1]  # the last grid point: the last value, seed 2
    cfg = _compose([f"+exp={exp}", *job], hydra=True)
    with open_dict(cfg):
        cfg.hydra.job.num = 7
    subdir = OmegaConf.select(cfg, "hydra.sweep.subdir")
    last = values[-1] if isinstance(values[-1], str) else f"{values[-1]:g}"
    assert subdir == f"7_{label}={last}_seed=2"
    assert len(subdir.encode()) < 255 and "/" not in subdir


def test_optuna_search_composes_onto_real_keys():
    cfg = _compose(["+exp=smoke", "hydra/sweeper=optuna_search"], hydra=True)
    sweeper = cfg.hydra.sweeper
    assert sweeper._target_.endswith("OptunaSweeper")
    assert sweeper.direction == "minimize"  # train returns RMS e1: lower is better
    flat = _flat(_compose(["+exp=smoke"]))
    for key in sweeper.params:
        assert key in flat and isinstance(flat[key], int | float), key


def test_a_tiny_optuna_search_finds_the_better_of_its_trials(tmp_path):
    sweep = tmp_path / "optuna"
    nice = ["nice", "-n", "10"] if shutil.which("nice") and os.nice(0) < 10 else []
    proc = subprocess.run(
        [
            *nice,
            sys.executable,
            str(ROOT / "scripts" / "train.py"),
            "-m",
            "+exp=smoke",
            "hydra/sweeper=optuna_search",
            "hydra.sweeper.n_trials=2",
            "trainer.episodes=1",
            "trainer.eval_every=0",
            "trainer.checkpoint_every=0",
            "trainer.progress=false",
            "logger.enabled=false",
            f"hydra.sweep.dir={sweep}",
            "hydra.sweep.subdir=${hydra.job.num}",  # as docs/sweeps.md says (file-name limit)
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=1200,
        env=os.environ.copy(),
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    results = yaml.safe_load((sweep / "optimization_results.yaml").read_text())
    trials = [json.loads(p.read_text()) for p in sorted(sweep.glob("*/metrics.json"))]
    assert len(trials) == 2
    values = [t["final"]["train_start"]["rms_e"][0] for t in trials]
    assert results["best_value"] == pytest.approx(min(values), rel=1e-12)
    best = sorted(sweep.glob("*/metrics.json"))[values.index(min(values))].parent
    overrides = yaml.safe_load((best / ".hydra" / "overrides.yaml").read_text())
    for name, value in results["best_params"].items():
        assert f"{name}={value}" in overrides
