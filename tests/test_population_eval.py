"""A population's periodic evaluation is one batched rollout of all agents × (eval starts +
selection-suite cases): each agent's slice equals its own two rollouts (independently computed
here with its single-run modules), a population trained with it keeps the same policies,
metrics and logged aggregates as one whose agents roll out alone, and with eval.compile the
compiled rollout gives the eager one."""

from __future__ import annotations

import json

import pytest
import torch

import rlsmc.evaluation.rollout as rollout_module
import rlsmc.evaluation.suite_eval as suite_eval
import rlsmc.training.population_eval as population_eval
from rlsmc.evaluation.rollout import rollout_starts
from rlsmc.evaluation.suite_eval import rollout_suite
from rlsmc.training.population import AgentRun, PopulationTrainer
from rlsmc.training.trainer import Trainer

from .conftest import compose_config

OVER = [
    "+exp=smoke",
    "trainer.population=2",
    "trainer.progress=false",
    "trainer.checkpoint_every=0",
    "trainer.eval_every=1",
    "trainer.keep=best",
    "trainer.selection_suite=validation",
    "+trainer.population_values.env.q_u=[0.0,0.3]",  # the rewards charge each agent's own
    "+eval.starts.side=[1.5,-0.5]",
    "uncertainty.noise_std=0.01",  # each single rollout draws its noise from a seed-0 generator
]


def _close(got: dict, want: dict) -> None:
    assert set(got) == set(want)
    for key, w in want.items():
        g = got[key]
        assert g.shape == w.shape, key
        if g.dtype == torch.bool:
            assert torch.equal(g, w), key
        else:  # the stacked actor's batched matmuls round differently from one network's
            torch.testing.assert_close(g, w, rtol=1e-5, atol=1e-6, msg=key)


def test_each_agents_slice_is_its_own_rollouts(tmp_path):
    pop = PopulationTrainer(compose_config("train", [*OVER, "trainer.episodes=3"], tmp_path))
    pop.run()  # trained weights, different per agent
    batched = pop.evaluation()
    assert pop.evaluation.C == 3 + len(pop.agents[0].selection.suite.cases)
    for k, a in enumerate(pop.agents):
        pop.sync(k)
        starts, suite = batched[k]
        horizon = int(a.cfg.eval.horizon)
        want = rollout_starts(a.loop, a.policy, a.eval_starts, None, horizon, a.cfg.env)
        assert list(starts) == ["train_start", "generalisation", "side"]
        for name in want:
            _close(starts[name], want[name])
        batch = a.selection.evaluator.batch
        _close(suite, rollout_suite(a.loop, a.policy, batch, horizon, a.cfg.env))
    # the agents differ (weights and q_u): a slice mix-up would not pass
    assert not torch.allclose(batched[0][0]["side"]["reward"], batched[1][0]["side"]["reward"])


def _run(out, batched: bool, monkeypatch) -> tuple[list[dict], int]:
    calls = []
    rollout = rollout_module.rollout

    def counting(*args, **kwargs):
        calls.append(args[2].shape[0])
        return rollout(*args, **kwargs)

    with monkeypatch.context() as m:
        for where in (rollout_module, suite_eval, population_eval):
            m.setattr(where, "rollout", counting)
        if not batched:  # every agent rolls out alone, as its single run
            m.setattr(AgentRun, "evaluate", Trainer.evaluate)
            m.setattr(PopulationTrainer, "final_evaluations", lambda self: [None] * self.K)
        over = [*OVER, "trainer.episodes=4", "trainer.report_suites=[test]"]
        cfg = compose_config("train", over, out)
        PopulationTrainer(cfg).run()
    agents = [json.loads((out / f"agent_{k}" / "metrics.json").read_text()) for k in range(2)]
    return agents, len(calls)


def test_a_population_with_batched_evaluation_keeps_what_alone_it_would(tmp_path, monkeypatch):
    together, n_together = _run(tmp_path / "together", True, monkeypatch)
    alone, n_alone = _run(tmp_path / "alone", False, monkeypatch)
    for t, a in zip(together, alone, strict=True):
        assert t["episode_returns"] == a["episode_returns"]  # evaluation leaves training alone
        assert t["policy_episode"] == a["policy_episode"]
        assert t["episodes_to_threshold"] == a["episodes_to_threshold"]
        for start in ("train_start", "generalisation", "side"):
            assert t["final"][start]["rms_e"] == pytest.approx(a["final"][start]["rms_e"], rel=1e-5)
        for suite in ("validation", "test"):
            got, want = t["final"]["suites"][suite], a["final"]["suites"][suite]
            assert got.keys() == want.keys()
            for group in want:
                assert got[group] == pytest.approx(want[group], rel=1e-5), (suite, group)
    for k in range(2):  # every case of the kept policy's test report
        got, want = (
            json.loads((tmp_path / run / f"agent_{k}" / "suite_test.json").read_text())
            for run in ("together", "alone")
        )
        rms = [[c["metrics"]["rms_e"][0] for c in r["cases"]] for r in (got, want)]
        assert rms[0] == pytest.approx(rms[1], rel=1e-5)
        assert [c["nominal_rms_e1"] for c in got["cases"]] == [
            c["nominal_rms_e1"] for c in want["cases"]
        ]
    # periodic evaluations after episodes 1..3 of each agent: 3 batched rollouts instead of
    # 3 × 2 agents × 2 (starts, suite); at the end 4 (last, kept, test suite, its nominal law)
    # instead of 2 agents × 6 (last and kept: starts and suite; test: nominal and policy)
    assert n_alone - n_together == (3 * 2 * 2 - 3) + (2 * 6 - 4)


def test_eval_compile_gives_the_eager_rollouts(tmp_path):
    """eval.compile=true: the batched rollout's samples torch.compile'd (with the suite's
    per-copy references and truths) give the eager trajectories to 1e-12."""
    cfg = compose_config("train", [*OVER, "trainer.episodes=1", "eval.compile=true"], tmp_path)
    pop = PopulationTrainer(cfg)
    compiled_loop, eager_loop = pop.evaluation.loop, pop.agents[0].loop
    assert compiled_loop is not eager_loop and compiled_loop._advance is not None
    used: list[str] = []
    for name, loop in (("compiled", compiled_loop), ("eager", eager_loop)):
        advance = loop.advance

        def spy(*args, _name=name, _advance=advance, **kwargs):
            used.append(_name)
            return _advance(*args, **kwargs)

        loop.advance = spy
    compiled = pop.evaluation()
    assert set(used) == {"compiled"}  # the compiled loop is the one rolled out
    used.clear()
    pop.evaluation.loop = eager_loop  # the agents' own (eager) loop
    eager = pop.evaluation()
    assert set(used) == {"eager"}
    for (cs, csuite), (es, esuite) in zip(compiled, eager, strict=True):
        for got, want in [*zip(cs.values(), es.values(), strict=True), (csuite, esuite)]:
            for key in want:
                torch.testing.assert_close(got[key], want[key], rtol=1e-12, atol=1e-12)
