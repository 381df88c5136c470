"""Training selects on the validation suite and reports the test suite once, after selection:
no test case is ever read before the policy is kept, and altering the test cases changes
nothing of the training or of the kept policy."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch
from omegaconf import OmegaConf

from rlsmc.evaluation.aggregates import selection_key
from rlsmc.runtime.errors import ConfigError
from rlsmc.sim.physics import make_loop, make_physics
from rlsmc.training.selection import Selection
from rlsmc.training.trainer import train

from .conftest import CONF, compose_config

EPISODES = 5  # periodic evaluations after episodes 1..4, the final one after episode 5


def _train(out: Path, report: str, *extra: str) -> dict:
    cfg = compose_config(
        "train",
        [
            "+exp=smoke",
            f"trainer.episodes={EPISODES}",
            "trainer.eval_every=1",
            "trainer.checkpoint_every=0",
            "trainer.keep=best",
            "trainer.selection_suite=validation",
            f"trainer.report_suites=[{report}]",
            *extra,
        ],
        out,
    )
    return train(cfg)


def test_selection_reads_validation_only_and_the_test_suite_never_selects(tmp_path, suite_calls):
    calls = suite_calls
    altered = OmegaConf.load(CONF / "suite" / "test.yaml")  # other test cases, same name
    altered.groups.grid.grid = {"x1": [-1.9, 1.9, 3], "x2": [-0.3, 0.3, 2]}
    altered.groups.plants.cases[0].plant.truth.m = 0.5
    OmegaConf.save(altered, tmp_path / "altered_test.yaml")

    runs, logs = {}, {}
    for name, report in (("test", "test"), ("altered", str(tmp_path / "altered_test.yaml"))):
        calls.clear()
        runs[name] = _train(tmp_path / name, report)
        logs[name] = list(calls)
        names = [n for n, _ in calls]
        # the test suite: once, after every validation evaluation (the loop's and the final ones)
        assert names[-1] == "test" and names.count("test") == 1
        assert set(names[:-1]) == {"validation"}
        # kept: the best (median, p90) of the validation evaluations of episodes 1..5
        keys = [selection_key(agg) for _, agg in calls[:EPISODES]]
        assert runs[name]["policy_episode"] == 1 + keys.index(min(keys))
        assert runs[name]["final"]["suites"]["validation"]["overall"] == calls[-2][1]
        assert runs[name]["final"]["suites"]["test"]["overall"] == calls[-1][1]
        for suite in ("validation", "test"):
            for ext in ("json", "md"):
                assert (tmp_path / name / f"suite_{suite}.{ext}").is_file()

    a, b = runs["test"], runs["altered"]
    assert a["final"]["suites"]["test"]["overall"]["cases"] == 75
    assert b["final"]["suites"]["test"]["overall"]["cases"] == 3 * 2 + 11
    assert a["policy_episode"] == b["policy_episode"]
    assert a["episode_returns"] == b["episode_returns"]
    assert a["final"]["train_start"] == b["final"]["train_start"]
    assert a["final"]["suites"]["validation"] == b["final"]["suites"]["validation"]
    assert logs["test"][:-1] == logs["altered"][:-1]
    pa = json.loads((tmp_path / "test" / "suite_validation.json").read_text())
    pb = json.loads((tmp_path / "altered" / "suite_validation.json").read_text())
    assert pa == pb
    # the validation aggregates in TensorBoard: after episodes 1..4 and the final evaluation
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    acc = EventAccumulator(str(tmp_path / "test" / "tb"))
    acc.Reload()
    for key in ("median_rms_e1", "p90_rms_e1", "worst_rms_e1", "frac_below_threshold", "failures"):
        values = [e.value for e in acc.Scalars(f"eval/validation/{key}")]
        assert values == pytest.approx([agg[key] for _, agg in logs["test"][:EPISODES]])


def test_selection_key_orders_the_validation_aggregates(tmp_path, suite_calls):
    """trainer.selection_key=[worst_rms_e1]: the kept policy is the periodic evaluation with the
    lowest worst case of the validation suite (the first of equals), whatever its median."""
    run = _train(tmp_path / "worst", "test", "trainer.selection_key=[worst_rms_e1]")
    worst = [agg["worst_rms_e1"] for name, agg in suite_calls[:EPISODES]]
    assert [n for n, _ in suite_calls[:EPISODES]] == ["validation"] * EPISODES
    assert run["policy_episode"] == 1 + worst.index(min(worst))


@pytest.mark.parametrize("select_from", [3, EPISODES + 1])
def test_select_from_keeps_only_later_evaluations(tmp_path, suite_calls, select_from):
    """trainer.select_from=k: every periodic evaluation is still scored, only those of episodes
    >= k compete (the best of them kept); none from k on: the last policy, as keep=last. The
    training itself is the same run's."""
    run = _train(tmp_path / "from", "test", f"trainer.select_from={select_from}")
    keys = [selection_key(agg) for name, agg in suite_calls[:EPISODES]]
    assert [n for n, _ in suite_calls[:EPISODES]] == ["validation"] * EPISODES
    if select_from <= EPISODES:
        late = keys[select_from - 1 :]
        assert run["policy_episode"] == select_from + late.index(min(late))
    else:
        assert run["policy_episode"] == EPISODES
    suite_calls.clear()
    last = _train(tmp_path / "last", "test", "trainer.keep=last")
    assert run["episode_returns"] == last["episode_returns"]
    if select_from > EPISODES:  # the last policy kept: keep=last's exports and final evaluation
        assert run["final"]["train_start"] == last["final"]["train_start"]
        weights = [
            torch.load(tmp_path / d / "policy.pt", weights_only=True) for d in ("from", "last")
        ]
        assert all(torch.equal(weights[0][n], weights[1][n]) for n in weights[1])


def test_selection_by_the_mean_of_group_medians(tmp_path, suite_reports):
    """selection_suite=validation_groups with selection_key=[mean_group_median_rms_e1]: the kept
    policy is the periodic evaluation whose groups' medians (numpy's, from the reported cases)
    have the lowest mean, and TensorBoard holds that mean after every evaluation."""
    reports = suite_reports
    run = _train(
        tmp_path / "groups",
        "test",
        "trainer.selection_suite=validation_groups",
        "trainer.selection_key=[mean_group_median_rms_e1]",
    )
    assert [r["suite"] for r in reports[:EPISODES]] == ["validation_groups"] * EPISODES

    def mean_of_group_medians(report):
        groups = {c["group"] for c in report["cases"]}
        per = [
            [c["metrics"]["rms_e"][0] for c in report["cases"] if c["group"] == g] for g in groups
        ]
        return float(np.mean([np.median(v) for v in per]))

    means = [mean_of_group_medians(r) for r in reports[:EPISODES]]
    assert run["policy_episode"] == 1 + means.index(min(means))
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    acc = EventAccumulator(str(tmp_path / "groups" / "tb"))
    acc.Reload()
    logged = [e.value for e in acc.Scalars("eval/validation_groups/mean_group_median_rms_e1")]
    assert logged == pytest.approx(means)


def test_a_reported_case_may_not_be_a_selection_case():
    cfg = compose_config(
        "train",
        ["+exp=paper", "trainer.selection_suite=validation", "trainer.report_suites=[validation]"],
    )
    with pytest.raises(ConfigError, match=r"trainer\.report_suites=.*selection suite validation"):
        Selection(cfg, make_loop(cfg, make_physics(cfg)))
    cfg = compose_config("train", ["+exp=paper", "trainer.report_suites=[nope]"])
    with pytest.raises(ConfigError, match=r"trainer\.report_suites=nope: no suite"):
        Selection(cfg, make_loop(cfg, make_physics(cfg)))
