"""Each recipe's `+exp` still composes what its committed runs trained: the run's own overrides
(with `+exp=` pointing at the experiment that names the recipe today, and any `env.error_power=`
override dropped, so the experiment must carry the reward itself) give the run's recorded
config.resolved.yaml, key for key. Settings added after a run are compared at the values
checkpoint.ADDED_SETTINGS gives old runs; paths, logging and tags say where and how a run was
written, not what it trained, and are left out. This is what lets the recipe move on (E46 gave
`+exp=robust` p = 1) while `+exp=robust_e42` and the older names keep meaning what they ran."""

from __future__ import annotations

from pathlib import Path

import pytest
from omegaconf import OmegaConf

from rlsmc.runtime.hparams import flat_config
from rlsmc.training.checkpoint import ADDED_SETTINGS
from tests.conftest import compose_config

RESULTS = Path(__file__).resolve().parents[1] / "docs" / "results"
# committed run dir -> the experiment that composes it today
RUNS = {
    "robust": "robust",  # E46, the recipe
    "robust_e42": "robust_e42",
    "robust_e41": "robust_e41",
    "robust_e38": "robust_e38",
    "robust_e37": "robust_e37",
    "robust_e34": "robust_dhat",
}
NOT_TRAINING = ("paths.", "logger.", "tags")


def _training_keys(flat: dict) -> dict:
    return {k: v for k, v in flat.items() if not k.startswith(NOT_TRAINING)}


@pytest.mark.parametrize("run_name", sorted(RUNS))
def test_the_experiment_composes_its_committed_run(run_name):
    run = RESULTS / run_name
    overrides = [str(o) for o in OmegaConf.load(run / ".hydra" / "overrides.yaml")]
    assert any(o.startswith("+exp=") for o in overrides)
    overrides = [
        f"+exp={RUNS[run_name]}" if o.startswith("+exp=") else o
        for o in overrides
        if not o.startswith("env.error_power=")
    ]
    got = flat_config(compose_config("train", overrides))
    want = flat_config(OmegaConf.load(run / "config.resolved.yaml"))
    for key, old_value in ADDED_SETTINGS.items():
        want.setdefault(key, old_value)
    got, want = _training_keys(got), _training_keys(want)
    differ = {k: (want.get(k, "<absent>"), got.get(k, "<absent>")) for k in got.keys() | want}
    differ = {k: v for k, v in differ.items() if v[0] != v[1]}
    assert not differ, f"{run_name}: (recorded, composed today) {differ}"


def test_the_recipe_and_e42_differ_only_in_the_reward_power():
    recipe = flat_config(compose_config("train", ["+exp=robust"]))
    e42 = flat_config(compose_config("train", ["+exp=robust_e42"]))
    differ = {k for k in recipe.keys() | e42 if recipe.get(k) != e42.get(k)}
    assert differ == {"env.error_power"}
    assert (recipe["env.error_power"], e42["env.error_power"]) == (1.0, 2.0)
