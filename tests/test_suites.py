"""Evaluation suites (conf/suite/): what the shipped suites contain, the aggregates, a suite's
batched rollout against every case rolled alone, and scripts/evaluate.py suite=test."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
import torch
from omegaconf import OmegaConf

from rlsmc.config.schema import validate_config
from rlsmc.evaluation.aggregates import (
    SELECTION_KEYS,
    aggregate,
    percentile,
    selection_aggregates,
    selection_key,
)
from rlsmc.evaluation.rollout import make_tolerances, rollout_batch, start_metrics
from rlsmc.evaluation.suite_eval import SuiteEvaluator, rollout_suite
from rlsmc.evaluation.suites import case_key, load_suite_node, make_suite
from rlsmc.runtime.errors import ConfigError
from rlsmc.sim.physics import make_loop, make_physics

from .conftest import CONF, ROOT, compose_config

PAPER_TRUTH = {"m": 0.8, "c_lin": 0.0, "c_quad": 2.2, "k": 5.5, "b": 1.5}
FEATURES = ["e", "ref"]


def off_parameter(case) -> tuple[str, float]:
    """The one true-plant parameter a case changes, and by how much relative to the paper's."""
    params = case.true.params()
    ((name, rel),) = {
        k: params[k] / PAPER_TRUTH[k] - 1 for k in PAPER_TRUTH if params[k] != PAPER_TRUTH[k]
    }.items()
    return name, rel


def paper_cfg(*overrides):
    return compose_config("train", ["+exp=paper", *overrides])


@pytest.fixture(scope="module")
def suites():
    cfg = paper_cfg()
    names = ("validation", "validation_groups", "test", "decision")
    return {n: make_suite(load_suite_node(n, "suite"), cfg) for n in names}


# -- what the shipped suites contain --------------------------------------------------------------


def test_test_and_validation_are_disjoint_and_exclude_the_training_case(suites):
    val, test = suites["validation"], suites["test"]
    assert not {c.key() for c in val.cases} & {c.key() for c in test.cases}
    physics = make_physics(paper_cfg())
    training = case_key([0.0, 0.0], [0.0, 0.0], physics.reference, physics.true)
    assert training not in {c.key() for c in test.cases}
    assert training in {c.key() for c in val.cases}  # validation keeps the training start
    # no validation start lies on the test grid
    grid_starts = {c.x0 for c in test.cases if c.group == "grid"}
    assert not grid_starts & {c.x0 for c in val.cases}


def test_the_decision_suite_is_disjoint_from_every_other_and_from_training(suites):
    """conf/suite/decision.yaml decides between recipes: no case of it is a case of the test,
    validation or validation_groups suite, nor the training case, and it has the test's groups
    but the paper start (20 grid starts, 6 plants, 4 references)."""
    decision = {c.key() for c in suites["decision"].cases}
    for other in ("test", "validation", "validation_groups"):
        assert not decision & {c.key() for c in suites[other].cases}, other
        starts = {c.x0 for c in suites[other].cases if c.group in ("grid", "starts")}
        assert not starts & {c.x0 for c in suites["decision"].cases if c.group == "grid"}
    physics = make_physics(paper_cfg())
    assert case_key([0.0, 0.0], [0.0, 0.0], physics.reference, physics.true) not in decision
    counts = {
        g: sum(c.group == g for c in suites["decision"].cases) for g in suites["decision"].groups
    }
    assert counts == {"grid": 20, "plants": 6, "references": 4}


def test_test_grid_covers_the_operating_region(suites):
    grid = [c for c in suites["test"].cases if c.group == "grid"]
    x1, x2 = sorted({c.x0[0] for c in grid}), sorted({c.x0[1] for c in grid})
    assert len(x1) >= 7 and len(x2) >= 7 and len(grid) == len(x1) * len(x2)
    assert -2 <= x1[0] <= -1.5 and 1.5 <= x1[-1] <= 2 and -2 <= x2[0] <= -1.5 and 1.5 <= x2[-1] <= 2
    assert (0.0, 0.0) not in {c.x0 for c in grid}
    assert all(c.xhat0 == c.x0 for c in grid)
    truth = make_physics(paper_cfg()).true
    assert all(c.true == truth and c.reference_node["name"] == "sine" for c in grid)


def test_test_holds_the_paper_start_plants_and_references_off_training(suites):
    test = suites["test"]
    by_group = {g: [c for c in test.cases if c.group == g] for g in test.groups}
    assert set(by_group) == {"grid", "paper_start", "plants", "references"}
    (paper,) = by_group["paper_start"]
    assert paper.x0 == paper.xhat0 == (2.0, -1.0)
    changed = set()
    for c in by_group["plants"]:
        name, rel = off_parameter(c)  # one parameter off per case
        changed.add((name, round(rel, 6)))
    assert changed == {
        (k, s * r) for k, r in (("m", 0.15), ("c_quad", 0.3), ("b", 0.3)) for s in (-1, 1)
    }
    refs = [c.reference_node for c in by_group["references"]]
    paper_sine = {"name": "sine", "amplitude": 1.0, "omega": 1.0, "phase": 0.0, "offset": -1.0}
    assert all(r != paper_sine for r in refs)
    assert {"amplitude": 1.5} in [
        {k: v for k, v in r.items() if paper_sine.get(k) != v} for r in refs
    ]
    assert any(r["name"] == "sine" and r["omega"] == 2.0 for r in refs)
    assert any(r["name"] == "sine" and r["offset"] == 0.0 for r in refs)
    assert any(r["name"] == "smooth_step" for r in refs)


def test_validation_is_small_and_near_training(suites):
    val = suites["validation"]
    assert 5 <= len(val.cases) <= 20
    for c in val.cases:
        params = c.true.params()
        assert all(abs(params[k] - v) <= 0.1 * abs(v) for k, v in PAPER_TRUTH.items())


def test_validation_groups_mirrors_the_test_groups_and_shares_no_case(suites):
    """The same groups as the test suite's starts, plants and references, with no case, no
    start and no grid coordinate in common, the plants between the training range (m ±10 %,
    c_quad, b ±20 %) and the test's (±15 %, ±30 %), and the references of the test's kinds."""
    val, test = suites["validation_groups"], suites["test"]
    assert set(val.groups) == {"grid", "plants", "references"}
    assert not {c.key() for c in val.cases} & {c.key() for c in test.cases}
    starts = {c.x0 for c in val.cases if c.group == "grid"}
    assert len(starts) >= 20 and not starts & {c.x0 for c in test.cases}
    test_x = {v for c in test.cases if c.group == "grid" for v in c.x0}
    assert not {v for x0 in starts for v in x0} & test_x  # off the test grid's lines too
    assert all(-2 <= v <= 2 for x0 in starts for v in x0)
    training = {"m": 0.10, "c_quad": 0.20, "b": 0.20}
    tested = {"m": 0.15, "c_quad": 0.30, "b": 0.30}
    for c in (c for c in val.cases if c.group == "plants"):
        name, rel = off_parameter(c)
        assert training[name] < abs(rel) < tested[name], (name, rel)
    refs = [c.reference_node for c in val.cases if c.group == "references"]
    test_refs = [c.reference_node for c in test.cases if c.group == "references"]
    assert {r["name"] for r in refs} == {r["name"] for r in test_refs} == {"sine", "smooth_step"}
    assert not [r for r in refs if r in test_refs]
    paper_sine = {"amplitude": 1.0, "omega": 1.0, "offset": -1.0}
    varied = {k for r in refs if r["name"] == "sine" for k, v in paper_sine.items() if r[k] != v}
    assert varied == {"amplitude", "omega", "offset"}


# -- aggregates -----------------------------------------------------------------------------------


def test_aggregates_on_hand_made_cases():
    rms = [0.3, 0.1, 0.5, 0.2, 0.4]
    nominal = [0.2, 0.2, 0.6, 0.2, 0.1]  # worse than nominal: 0.3 > 0.2 and 0.4 > 0.1 (0.2 = 0.2)
    a = aggregate(rms, [False] * 5, nominal, [False] * 5, threshold=0.25)
    assert a["median_rms_e1"] == pytest.approx(0.3)
    assert a["p90_rms_e1"] == pytest.approx(0.46)  # position 0.9·4 = 3.6 between 0.4 and 0.5
    assert a["p90_rms_e1"] == pytest.approx(np.percentile(rms, 90))
    assert a["worst_rms_e1"] == 0.5 and a["frac_below_threshold"] == pytest.approx(0.4)
    assert (a["failures"], a["diverged"], a["worse_than_nominal"]) == (2, 0, 2)
    # a sixth case diverged: its small held value counts as +inf
    b = aggregate([*rms, 0.01], [False] * 5 + [True], [*nominal, 0.3], [False] * 6, 0.25)
    assert b["median_rms_e1"] == pytest.approx(0.35) and b["cases"] == 6
    assert math.isinf(b["p90_rms_e1"]) and math.isinf(b["worst_rms_e1"])
    assert b["frac_below_threshold"] == pytest.approx(2 / 6)
    assert (b["failures"], b["diverged"], b["worse_than_nominal"]) == (3, 1, 2)
    # a case where the nominal law diverged is no "worse than nominal"
    c = aggregate([5.0], [False], [0.1], [True], 0.25)
    assert c["failures"] == 0
    assert percentile([math.inf, math.inf], 50) == math.inf
    assert selection_key({"median_rms_e1": math.nan, "p90_rms_e1": 1.0}) == (math.inf, 1.0)
    assert selection_key(a) < selection_key(b)
    # another order: the first named aggregate decides, ties by the next
    assert selection_key(a, ("worst_rms_e1", "median_rms_e1")) == (0.5, pytest.approx(0.3))
    lo_median = {"median_rms_e1": 0.1, "p90_rms_e1": 0.9, "worst_rms_e1": 1.0}
    lo_p90 = {"median_rms_e1": 0.2, "p90_rms_e1": 0.3, "worst_rms_e1": 1.0}
    assert selection_key(lo_median) < selection_key(lo_p90)
    assert selection_key(lo_p90, ("p90_rms_e1",)) < selection_key(lo_median, ("p90_rms_e1",))
    # the schema accepts every selection key and nothing else
    for name in SELECTION_KEYS:
        validate_config(paper_cfg(f"trainer.selection_key=[{name}]"))
    with pytest.raises(ConfigError, match=r"trainer\.selection_key"):
        validate_config(paper_cfg("trainer.selection_key=[mean_rms_e1]"))


def test_mean_group_median_weighs_every_group_the_same():
    """Groups of 3 and 1 cases with medians 0.2 and 0.6: the mean over groups is 0.4 whatever
    their sizes (over all 4 cases the median would be 0.25); a diverged group's +inf wins
    nothing; a suite of one group gives its median."""
    starts = aggregate([0.1, 0.2, 0.3], [False] * 3, [1.0] * 3, [False] * 3, 0.25)
    refs = aggregate([0.6], [False], [1.0], [False], 0.25)
    overall = aggregate([0.1, 0.2, 0.3, 0.6], [False] * 4, [1.0] * 4, [False] * 4, 0.25)
    agg = selection_aggregates({"overall": overall, "starts": starts, "references": refs})
    assert agg["mean_group_median_rms_e1"] == pytest.approx(0.4)
    assert agg["median_rms_e1"] == pytest.approx(0.25)  # the overall ones stay
    key = ("mean_group_median_rms_e1", "median_rms_e1")
    assert selection_key(agg, key) == (pytest.approx(0.4), pytest.approx(0.25))
    dead = aggregate([0.6], [True], [1.0], [False], 0.25)
    agg_dead = selection_aggregates({"overall": overall, "starts": starts, "references": dead})
    assert math.isinf(agg_dead["mean_group_median_rms_e1"])
    assert selection_key(agg, key) < selection_key(agg_dead, key)
    alone = selection_aggregates({"overall": starts, "starts": starts})
    assert alone["mean_group_median_rms_e1"] == pytest.approx(0.2)


# -- a suite's batched rollout equals every case rolled alone -------------------------------------


def raw_cases(name: str):
    """(case name, x0, overrides) per non-grid case of conf/suite/<name>.yaml, read here from
    the YAML (not from the resolved cases): the case as its own run's config overrides."""
    node = OmegaConf.to_container(OmegaConf.load(CONF / "suite" / f"{name}.yaml"))
    for group, spec in node["groups"].items():
        for i, case in enumerate(spec.get("cases") or []):
            case = {**{k: spec[k] for k in ("x0", "reference", "plant") if k in spec}, **case}
            overrides = []
            if case.get("reference"):
                ref = dict(case["reference"])
                overrides.append(f"reference={ref.pop('name')}")
                overrides += [f"reference.{k}={v}" for k, v in ref.items()]
            for k, v in (case.get("plant") or {}).get("truth", {}).items():
                overrides.append(f"plant.truth.{k}={v}")
            yield case.get("name", f"{group}[{i}]"), case["x0"], overrides


@pytest.mark.parametrize("law", ["nominal", "oracle"])
def test_suite_rollout_equals_each_case_rolled_alone(law):
    horizon = 25
    base = paper_cfg(f"env.features={FEATURES}")
    suite = make_suite(load_suite_node("validation", "suite"), base)
    test = make_suite(load_suite_node("test", "suite"), base)
    grid = [c for c in test.cases if c.group == "grid"][::21]  # 4 of the 64 grid points
    suite.cases.extend([c for c in test.cases if c.group != "grid"] + grid)
    loop = make_loop(base, make_physics(base), law=law, compile=False)
    nominal = make_loop(base, make_physics(base), law="nominal", compile=False)
    tol = make_tolerances(base.eval)

    def policy(obs):
        return 0.8 * obs[:, 0] - 0.5 * obs[:, 1] + 0.3 * obs[:, 2]

    ev = SuiteEvaluator(suite, loop, nominal, horizon, base.env, tol, 0.1)
    report = ev(policy, law)
    traj = rollout_suite(loop, policy, ev.batch, horizon, base.env)
    by_name = {c["name"]: (i, c) for i, c in enumerate(report["cases"])}
    expected = [(n, x0, o) for s in ("validation", "test") for n, x0, o in raw_cases(s)]
    expected += [(c.name, list(c.x0), []) for c in grid]
    assert len(expected) == len(suite.cases)
    for name, x0, overrides in expected:
        i, case = by_name[name]
        cfg = paper_cfg(f"env.features={FEATURES}", *overrides)
        single_loop = make_loop(cfg, make_physics(cfg), law=law, compile=False)
        x = torch.tensor([x0], dtype=torch.float64)
        single = rollout_batch(single_loop, policy, x, None, horizon, cfg.env)
        for key in ("x", "x_hat", "ref", "e", "u", "u1", "reward"):
            assert torch.allclose(traj[key][i], single[key][0], atol=1e-12, rtol=0), (name, key)
        want = start_metrics(single_loop, single, tol)
        assert case["metrics"]["rms_e"] == pytest.approx(want["rms_e"], abs=1e-12), name
        assert case["metrics"]["iae_e1"] == pytest.approx(want["iae_e1"], abs=1e-12), name


# -- bad suites are one-line config errors --------------------------------------------------------


@pytest.mark.parametrize(
    ("patch", "key"),
    [
        ({"groups": {"g": {"cases": [{"x0": [1.0]}]}}}, r"suite\.groups\.g\.cases\[0\]\.x0"),
        (
            {"groups": {"g": {"cases": [{"x0": [0, 0], "reference": {"name": "square"}}]}}},
            r"suite\.groups\.g\.cases\[0\]\.reference\.name",
        ),
        (
            {
                "groups": {
                    "g": {"cases": [{"x0": [0, 0], "reference": {"name": "sine", "freq": 2}}]}
                }
            },
            r"suite\.groups\.g\.cases\[0\]\.reference\.freq",
        ),
        (
            {"groups": {"g": {"cases": [{"x0": [0, 0], "plant": {"truth": {"mm": 1}}}]}}},
            r"suite\.groups\.g\.cases\[0\]\.plant\.truth\.mm",
        ),
        (
            {"groups": {"g": {"cases": [{"x0": [0, 0], "plant": {"truth": {"m": -1}}}]}}},
            r"suite\.groups\.g\.cases\[0\]\.plant\.truth\.m",
        ),
        (
            {"groups": {"g": {"grid": {"x1": [1, -1, 3], "x2": [0, 1, 2]}}}},
            r"suite\.groups\.g\.grid\.x1",
        ),
        (
            {
                "groups": {
                    "g": {"cases": [{"x0": [0, 0], "name": "a"}, {"x0": [1, 0], "name": "a"}]}
                }
            },
            r"case name 'a' is used twice",
        ),
        ({"groups": {"g": {}}}, r"suite\.groups\.g: needs a grid or cases"),
        (
            {"plant": "duffing", "groups": {"g": {"cases": [{"x0": [0, 0]}]}}},
            r"suite\.plant=duffing",
        ),
        ({"grups": {}}, r"suite\.grups"),
    ],
)
def test_bad_suite_names_the_key(patch, key):
    with pytest.raises(ConfigError, match=key):
        make_suite({"name": "bad", **patch}, paper_cfg())


def test_a_suite_for_another_plant_is_refused():
    with pytest.raises(ConfigError, match=r"suite\.plant=mass_spring_damper.*duffing"):
        make_suite(load_suite_node("test", "suite"), compose_config("train", ["+exp=duffing"]))
    with pytest.raises(ConfigError, match=r"trainer\.selection_suite=nope: no suite"):
        load_suite_node("nope", "trainer.selection_suite")


# -- scripts/evaluate.py suite=test ---------------------------------------------------------------


def test_evaluate_script_writes_the_suite_report(tmp_path):
    run = tmp_path / "run"
    cmd = [
        sys.executable,
        "scripts/evaluate.py",
        "+exp=paper",
        "suite=test",
        "controller=nominal",
        f"hydra.run.dir={run}",
    ]
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    report = json.loads((run / "suite_test.json").read_text())
    assert len(report["cases"]) == 75 and report["controller"] == "nominal"
    assert set(report["aggregates"]) == {"overall", "grid", "paper_start", "plants", "references"}
    overall = report["aggregates"]["overall"]
    assert overall["failures"] == 0 and overall == report["nominal"]["aggregates"]["overall"]
    metrics = json.loads((run / "metrics.json").read_text())
    assert metrics["suites"]["test"] == report["aggregates"]
    # the paper start inside the batched suite = the single rollout from eval.starts
    (paper,) = [c for c in report["cases"] if c["group"] == "paper_start"]
    want = metrics["starts"]["generalisation"]["rms_e"][0]
    assert paper["metrics"]["rms_e"][0] == pytest.approx(want, rel=1e-12)
    md = (run / "suite_test.md").read_text()
    assert "| overall | 75 |" in md and md.count("\n| grid[") == 64
    png = (run / "suite_test_grid.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"


def test_report_tables_do_not_take_final_suites_for_a_start():
    from rlsmc.reporting.runs import run_values

    final = {"train_start": {"rms_e": [0.5, 0.1]}, "suites": {"test": {"overall": {}}}}
    values = run_values({"final": final, "episodes_to_threshold": None})
    assert "rms_e1/train_start" in values and not any("suites" in k for k in values)
