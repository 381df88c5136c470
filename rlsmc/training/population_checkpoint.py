"""A population's checkpoint (population.pt in its run dir): the stacked networks, targets and
per-agent Adam moments, the replay, the noise, the env's carrier and generator, every agent's
counters and kept actor, and the global RNGs, as plain data (torch.load(weights_only=True),
like rlsmc/training/checkpoint.py); written atomically, loaded with one-line errors."""

from __future__ import annotations

import dataclasses
import random
from pathlib import Path

import numpy as np
import torch
from tensordict import TensorDictBase

from rlsmc.runtime.errors import ConfigError
from rlsmc.runtime.hparams import flat_config
from rlsmc.runtime.io import atomic_open, first_line
from rlsmc.training.checkpoint import (
    _check_best,
    _check_counter,
    _numpy_rng_data,
    _numpy_rng_state,
    _python_rng_data,
    _python_rng_state,
    _tensordict_data,
    _tensordict_from_data,
    check_resumable,
    load_data,
)

FILENAME = "population.pt"
KEYS = ("config", "updater", "replay", "noise", "carrier", "agents", "rng")


def population_state(pop) -> dict:
    """Everything a resumed population needs to continue bit for bit (`pop`: PopulationTrainer)."""
    carrier: TensorDictBase = pop.carrier
    return {
        "config": flat_config(pop.cfg),
        "updater": pop.updater.state_dict(),
        "replay": pop.replay.state_dict(),
        "noise": pop.noise.state_dict(),
        "carrier": _tensordict_data(carrier.cpu().clone()),
        "agents": [
            {"counters": dataclasses.asdict(a.counters), "best": a.best} for a in pop.agents
        ],
        "rng": {
            "torch": torch.get_rng_state(),
            "numpy": _numpy_rng_data(np.random.get_state()),
            "python": _python_rng_data(random.getstate()),
            "env": pop.env.base_env.rng.get_state(),
            "env_groups": [g.get_state() for g in pop.env.base_env.group_rngs or []],
        },
    }


def save_population(folder: str | Path, state: dict) -> Path:
    path = Path(folder) / FILENAME
    with atomic_open(path, "wb") as fh:
        torch.save(state, fh)
    return path


def load_population(run_dir: str | Path, cfg) -> dict:
    """The checkpoint of the population run dir `run_dir`, whose config must be cfg's."""
    state = load_data(run_dir, FILENAME, KEYS)
    check_resumable(state["config"], cfg)
    return state


def restore_population(state: dict, pop) -> TensorDictBase:
    """Load `state` into the population `pop`; the carrier the loop continues from."""
    try:
        for a, saved in zip(pop.agents, state["agents"], strict=True):
            for key, value in saved["counters"].items():
                _check_counter(a.counters, key, value)
                setattr(a.counters, key, value)
            _check_best(saved["best"], a.agent.actor.module.state_dict())
            a.best.clear()
            a.best.update(saved["best"])
        pop.updater.load_state_dict(state["updater"])
        pop.replay.load_state_dict(state["replay"])
        pop.noise.load_state_dict(state["noise"])
        carrier = _tensordict_from_data(state["carrier"]).to(pop.env.device)
        rng = state["rng"]
        torch.set_rng_state(rng["torch"])
        np.random.set_state(_numpy_rng_state(rng["numpy"]))
        random.setstate(_python_rng_state(rng["python"]))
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
