"""The committed runs still mean what they say: `scripts/evaluate.py controller=policy` on every
committed seed of docs/results/{paper,paper_improved}/seed_* and robust/agent_* reproduces that
run's final metrics (RMS e from the training start and from [2, −1]) from its policy file and its
own overrides."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf, open_dict

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "results"
RUNS = sorted([*RESULTS.glob("paper*/seed_*"), *RESULTS.glob("robust/agent_*")])
# seed 0 of each experiment in the default suite, every other seed with -m slow
FIRST = ("seed_0", "agent_0")
CASES = [pytest.param(run, marks=() if run.name in FIRST else pytest.mark.slow) for run in RUNS]


@pytest.mark.parametrize("run", CASES, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_committed_policy_reproduces_its_metrics(run, tmp_path):
    from rlsmc.evaluation.run import evaluate

    overrides = [str(o) for o in OmegaConf.load(run / ".hydra" / "overrides.yaml")]
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        cfg = compose(
            "evaluate",
            overrides=[*overrides, "controller=policy", f"policy.run_dir={run}"],
        )
    with open_dict(cfg):
        cfg.paths.output_dir = str(tmp_path)
    got = evaluate(cfg)["starts"]
    want = json.loads((run / "metrics.json").read_text())["final"]
    # The committed metrics were computed on Intel Xeons; another CPU's float32 kernels round
    # otherwise (an AMD EPYC, measured: 1.7e-5 relative on paper/seed_0, whose drifted policy
    # amplifies it, <= 1.7e-6 on the other 14), and a population agent's come from the stacked
    # actor's batched matmuls (rlsmc/agent/ensemble.py). A change of physics, law or policy file
    # moves these RMS errors by far more than 1e-4.
    rel = 1e-4
    for start in ("train_start", "generalisation"):
        assert got[start]["rms_e"] == pytest.approx(want[start]["rms_e"], rel=rel, abs=1e-9)


def test_every_headline_seed_is_checked():
    assert len(RUNS) == 15
