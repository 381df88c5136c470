"""A population's checkpoint (population.pt in its run dir): the stacked networks, targets and
per-agent Adam moments, the replay, the noise, the env's carrier and generator, every agent's
counters and kept actor, and the global RNGs, as plain data (torch.load(weights_only=True),
like rlsmc/training/checkpoint.py); written atomically, loaded with one-line errors."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from tensordict import TensorDictBase

from rlsmc.runtime.errors import ConfigError
from rlsmc.runtime.hparams import flat_config
from rlsmc.runtime.io import first_line
from rlsmc.training.checkpoint import (
    _check_best,
    _tensordict_data,
    _tensordict_from_data,
    check_resumable,
    global_rngs,
    load_data,
    restore_average,
    restore_counters,
    save_checkpoint,
    set_global_rngs,
)

FILENAME = "population.pt"
KEYS = ("config", "updater", "replay", "noise", "carrier", "agents", "rng")


def population_state(pop) -> dict:
    """Everything a resumed population needs to continue bit for bit (`pop`: PopulationTrainer)."""
    carrier: TensorDictBase = pop.carrier
    averaged = {} if pop.average is None else {"average": pop.average.state_dict()}
    return {
        **averaged,
        "config": flat_config(pop.cfg),
        "updater": pop.updater.state_dict(),
        "replay": pop.replay.state_dict(),
        "noise": pop.noise.state_dict(),
        "carrier": _tensordict_data(carrier.cpu().clone()),
        "agents": [
            {"counters": dataclasses.asdict(a.counters), "best": a.best} for a in pop.agents
        ],
        "rng": {
            **global_rngs(),
            "env": pop.env.base_env.rng.get_state(),
            "env_groups": [g.get_state() for g in pop.env.base_env.group_rngs or []],
        },
    }


def save_population(folder: str | Path, state: dict) -> Path:
    return save_checkpoint(folder, state, FILENAME)


def load_population(run_dir: str | Path, cfg) -> dict:
    """The checkpoint of the population run dir `run_dir`, whose config must be cfg's."""
    state = load_data(run_dir, FILENAME, KEYS)
    check_resumable(state["config"], cfg)
    return state


def restore_population(state: dict, pop) -> TensorDictBase:
    """Load `state` into the population `pop`; the carrier the loop continues from."""
    try:
        for a, saved in zip(pop.agents, state["agents"], strict=True):
            restore_counters(a.counters, saved["counters"])
            _check_best(saved["best"], a.agent.actor.module.state_dict())
            a.best.clear()
            a.best.update(saved["best"])
        pop.updater.load_state_dict(state["updater"])
        if pop.average is not None:
            restore_average(state, pop.average, pop.out)
        pop.replay.load_state_dict(state["replay"])
        pop.noise.load_state_dict(state["noise"])
        carrier = _tensordict_from_data(state["carrier"]).to(pop.env.device)
        rng = state["rng"]
        set_global_rngs(rng)
        pop.env.base_env.rng.set_state(rng["env"])
        groups = pop.env.base_env.group_rngs or []
        for g, saved_state in zip(groups, rng["env_groups"], strict=True):
            g.set_state(saved_state)
    except Exception as err:
        raise ConfigError(
            f"trainer.resume={pop.out}: corrupt {FILENAME} (does not fit this population:"
            f" {type(err).__name__}: {first_line(err, 100)})"
        ) from None
    return carrier
