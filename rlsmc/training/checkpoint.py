"""Checkpoints of a training run: what they hold (the agent, the env's carrier and generator,
the counters, every RNG), written atomically (temp file + rename) and loaded with clear errors."""

from __future__ import annotations

import dataclasses
import random
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tensordict import TensorDictBase

from rlsmc.runtime.errors import ConfigError
from rlsmc.runtime.hparams import flat_config
from rlsmc.runtime.io import atomic_open

FILENAME = "checkpoint.pt"
# What training_state holds and restore_training reads back.
KEYS = (
    "config",
    "loss",
    "opt_actor",
    "opt_critic",
    "buffer",
    "explore",
    "carrier",
    "counters",
    "best",
    "rng",
)


# Settings that may differ between a run and its resumption.
RESUMABLE_DIFFS = ("trainer.resume", "trainer.progress", "paths.output_dir", "logger")


def training_state(cfg, agent, env, carrier: TensorDictBase, counters, best: dict) -> dict:
    """Everything a resumed run needs to continue bit for bit (`agent`: rlsmc.agent.factory.Agent,
    `env`: the TransformedEnv whose base env owns the noise generator, `counters`: a dataclass)."""
    return {
        "config": flat_config(cfg),
        "loss": agent.loss.state_dict(),
        "opt_actor": agent.opt_actor.state_dict(),
        "opt_critic": agent.opt_critic.state_dict(),
        "buffer": _buffer_state(agent.buffer),
        "explore": agent.explore.state_dict(),
        "carrier": carrier.cpu().clone(),
        "counters": dataclasses.asdict(counters),
        "best": best,
        "rng": {
            "torch": torch.get_rng_state(),
            "numpy": np.random.get_state(),
            "python": random.getstate(),
            "buffer": agent.generator.get_state(),
            "env": env.base_env.rng.get_state(),
        },
    }


def restore_training(state: dict, agent, env, counters) -> TensorDictBase:
    """Load `state` (training_state's) into the agent, env, counters and RNGs; returns the
    carrier tensordict the loop continues from."""
    agent.loss.load_state_dict(state["loss"])
    agent.opt_actor.load_state_dict(state["opt_actor"])
    agent.opt_critic.load_state_dict(state["opt_critic"])
    agent.buffer.load_state_dict(state["buffer"])
    agent.explore.load_state_dict(state["explore"])
    for key, value in state["counters"].items():
        setattr(counters, key, value)
    rng = state["rng"]
    torch.set_rng_state(rng["torch"])
    np.random.set_state(rng["numpy"])
    random.setstate(rng["python"])
    agent.generator.set_state(rng["buffer"])
    env.base_env.rng.set_state(rng["env"])
    return state["carrier"].to(env.device)


def check_resumable(saved_config: dict, cfg) -> None:
    """A resumed run must use the checkpoint's configuration (but RESUMABLE_DIFFS)."""
    now = flat_config(cfg)
    for key, value in saved_config.items():
        if key.startswith(RESUMABLE_DIFFS):
            continue
        if now.get(key) != value:
            raise ConfigError(
                f"{key}={now.get(key)!r}: differs from the checkpoint's {value!r}; "
                "a resumed run must use the same configuration"
            )


def _buffer_state(buffer) -> dict:
    """The buffer's state with the storage's unwritten rows zeroed: LazyTensorStorage allocates
    them with torch.empty, so they would carry arbitrary (possibly non-finite) bytes."""
    storage = buffer.storage
    if storage.initialized and len(storage) < storage.max_size:
        storage._storage[len(storage) :].zero_()  # rows never sampled, overwritten when written
    return buffer.state_dict()


def save_checkpoint(folder: str | Path, state: dict[str, Any]) -> Path:
    path = Path(folder) / FILENAME
    with atomic_open(path, "wb") as fh:
        torch.save(state, fh)
    return path


def load_checkpoint(run_dir: str | Path) -> dict[str, Any]:
    folder = Path(run_dir)
    if not folder.is_dir():
        raise ConfigError(f"trainer.resume={run_dir}: no such run dir")
    path = folder / FILENAME
    if not path.is_file():
        raise ConfigError(f"trainer.resume={run_dir}: no {FILENAME} in that run dir")
    try:
        state = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as err:  # a truncated or foreign file
        raise ConfigError(
            f"trainer.resume={run_dir}: corrupt {FILENAME} ({type(err).__name__})"
        ) from None
    missing = [k for k in KEYS if not isinstance(state, dict) or k not in state]
    if missing:
        raise ConfigError(
            f"trainer.resume={run_dir}: corrupt {FILENAME} (no {missing[0]!r}; not written by"
            " rlsmc's training)"
        )
    return state
