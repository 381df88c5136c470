"""optim.lr_decay_to / lr_decay_from: the rates are the configured ones until the decay starts,
then fall linearly to lr_decay_to x them at the last episode; a population agent follows its
single run's schedule (its own episodes, its own rates); the default leaves runs untouched
(tests/test_golden.py)."""

from __future__ import annotations

import pytest

from rlsmc.agent.lr_schedule import lr_factor
from rlsmc.training.population import PopulationTrainer
from rlsmc.training.trainer import Trainer

from .conftest import compose_config
from .test_population import SHORT, _weights_diff

DECAY = ["optim.lr_decay_to=0.1", "optim.lr_decay_from=0.5"]


def test_factor_is_flat_then_linear_to_the_final_fraction():
    assert [lr_factor(e, 10, 0.5, 0.1) for e in (0, 3, 5)] == [1.0, 1.0, 1.0]
    assert lr_factor(6, 10, 0.5, 0.1) == pytest.approx(1 - 0.9 * 1 / 5)
    assert lr_factor(8, 10, 0.5, 0.1) == pytest.approx(1 - 0.9 * 3 / 5)
    assert lr_factor(10, 10, 0.5, 0.1) == pytest.approx(0.1)
    assert lr_factor(12, 10, 0.5, 0.1) == pytest.approx(0.1)  # past the end: held
    assert lr_factor(7, 10, 0.0, 0.5) == pytest.approx(1 - 0.5 * 0.7)
    assert all(lr_factor(e, 10, 0.5, 1.0) == 1.0 for e in range(12))


def _rates(trainer: Trainer) -> tuple[float, float]:
    up = trainer.agent.updater
    return up.opt_actor.param_groups[0]["lr"], up.opt_critic.param_groups[0]["lr"]


def test_a_single_run_ends_at_the_final_fraction_of_its_rates(tmp_path):
    cfg = compose_config("train", [*SHORT, *DECAY], tmp_path / "run")
    trainer = Trainer(cfg)
    assert _rates(trainer) == (cfg.optim.actor_lr, cfg.optim.critic_lr)
    trainer.run()
    actor, critic = _rates(trainer)
    assert actor == pytest.approx(0.1 * cfg.optim.actor_lr, rel=1e-12)
    assert critic == pytest.approx(0.1 * cfg.optim.critic_lr, rel=1e-12)


def test_agent_k_follows_its_single_runs_schedule(tmp_path):
    """Two agents with different actor rates, both decaying: each matches its single run to
    float tolerance (a population that kept the configured rates, or applied agent 0's to both,
    would not)."""
    per_agent = ["+trainer.population_values.optim.actor_lr=[1e-3,3e-3]"]
    cfg = compose_config(
        "train", [*SHORT, *DECAY, "trainer.population=2", "seed=4", *per_agent], tmp_path / "p"
    )
    pop = PopulationTrainer(cfg)
    metrics = pop.run()["agents"]
    for k, (seed, lr) in enumerate(((4, 1e-3), (5, 3e-3))):
        overrides = [*SHORT, *DECAY, f"seed={seed}", f"optim.actor_lr={lr}"]
        single = Trainer(compose_config("train", overrides, tmp_path / f"s{k}"))
        want = single.run()
        assert metrics[k]["updates"] == want["updates"] >= 50
        assert _weights_diff(pop, k, single) <= 1e-5
        assert pop.updater.opt_actor.lr[k] == pytest.approx(_rates(single)[0], rel=1e-12)
        assert pop.updater.opt_critic.lr[k] == pytest.approx(_rates(single)[1], rel=1e-12)


def test_no_decay_for_the_constant_single_run_and_the_decayed_one_differs(tmp_path):
    flat = Trainer(compose_config("train", SHORT, tmp_path / "flat"))
    flat.run()
    decayed = Trainer(compose_config("train", [*SHORT, "optim.lr_decay_to=0.01"], tmp_path / "d"))
    decayed.run()
    assert _rates(flat) == (flat.cfg.optim.actor_lr, flat.cfg.optim.critic_lr)
    w_flat = flat.agent.actor.module.state_dict()
    w_decayed = decayed.agent.actor.module.state_dict()
    assert any(not (w_flat[n] == w_decayed[n]).all() for n in w_flat)
