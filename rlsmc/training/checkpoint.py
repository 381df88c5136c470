"""Checkpoints of a training run: what they hold (the agent, the env's carrier and generator,
the counters, every RNG), written atomically (temp file + rename) and loaded with clear errors.

A checkpoint is data: tensors, numbers, strings and plain containers only, so that it loads with
`torch.load(weights_only=True)` (no pickled object, no code). The few non-plain items are
converted on save and back on load: the env's carrier TensorDict (a nested dict of tensors and
its batch size), numpy's RNG state (its key as an int64 tensor) and python's (lists of ints).
A checkpoint from someone else's run dir can therefore set numbers, never run code; one that is
not what it should be is a ConfigError (docs/reliability.md: Trust)."""

from __future__ import annotations

import dataclasses
import random
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import torch
from omegaconf import OmegaConf
from tensordict import TensorDict, TensorDictBase

from rlsmc.agent.lr_schedule import decays
from rlsmc.runtime.errors import ConfigError
from rlsmc.runtime.hparams import flat_config
from rlsmc.runtime.io import atomic_open, first_line, load_refusal
from rlsmc.runtime.preflight import override_key
from rlsmc.runtime.provenance import RESOLVED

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
# Settings added since checkpoints were first written, with the value that does what a run did
# before them: a checkpoint without the key resumes when the run leaves it at that value.
ADDED_SETTINGS = {"trainer.policy_average": 0.0, "trainer.select_from": 0, "env.error_power": 2.0}
BUDGET = "trainer.episodes"  # may grow on resume: check_extended_budget


def training_state(
    cfg, agent, env, carrier: TensorDictBase, counters, best: dict, average=None
) -> dict:
    """Everything a resumed run needs to continue bit for bit (`agent`: rlsmc.agent.factory.Agent,
    `env`: the TransformedEnv whose base env owns the noise generator, `counters`: a dataclass,
    `average`: the WeightAverage of trainer.policy_average, if any)."""
    averaged = {} if average is None else {"average": average.state_dict()}
    return {
        **averaged,
        "config": flat_config(cfg),
        "loss": agent.loss.state_dict(),
        "opt_actor": agent.opt_actor.state_dict(),
        "opt_critic": agent.opt_critic.state_dict(),
        "buffer": _buffer_state(agent.buffer),
        "explore": agent.explore.state_dict(),
        "carrier": _tensordict_data(carrier.cpu().clone()),
        "counters": dataclasses.asdict(counters),
        "best": best,
        "rng": {
            **global_rngs(),
            "buffer": agent.generator.get_state(),
            "env": env.base_env.rng.get_state(),
        },
    }


def restore_training(
    state: dict, agent, env, counters, run_dir: str | Path | None = None
) -> TensorDictBase:
    """Load `state` (training_state's) into the agent, env, counters and RNGs; returns the
    carrier tensordict the loop continues from. A state that does not fit this agent (other
    shapes, missing entries, values of the wrong type) is a ConfigError naming `run_dir`."""
    try:
        restore_counters(counters, state["counters"])
        _check_best(state["best"], agent.actor.module.state_dict())
        agent.loss.load_state_dict(state["loss"])
        agent.opt_actor.load_state_dict(state["opt_actor"])
        agent.opt_critic.load_state_dict(state["opt_critic"])
        agent.buffer.load_state_dict(state["buffer"])
        agent.explore.load_state_dict(state["explore"])
        carrier = _tensordict_from_data(state["carrier"]).to(env.device)
        rng = state["rng"]
        set_global_rngs(rng)
        agent.generator.set_state(rng["buffer"])
        env.base_env.rng.set_state(rng["env"])
    except Exception as err:  # a crafted or foreign state: one line, not a traceback
        where = f"trainer.resume={run_dir}" if run_dir is not None else "trainer.resume"
        raise ConfigError(
            f"{where}: corrupt {FILENAME} (does not fit this run: {type(err).__name__}:"
            f" {first_line(err, 100)})"
        ) from None
    return carrier


def restore_average(state: dict, average, run_dir: str | Path | None = None) -> None:
    """The averaged actor weights of a checkpoint (`state`: training_state's or a population's)
    into `average` (a WeightAverage); a ConfigError naming `run_dir` when they do not fit."""
    try:
        weights = state["average"]
        _check_best({"actor": weights}, average.module.state_dict())
        average.load_state_dict(weights)
    except Exception as err:
        where = f"trainer.resume={run_dir}" if run_dir is not None else "trainer.resume"
        raise ConfigError(
            f"{where}: corrupt checkpoint (no averaged actor of this run:"
            f" {type(err).__name__}: {first_line(err, 100)})"
        ) from None


def check_resumable(saved_config: dict, cfg) -> None:
    """A resumed run must use the checkpoint's configuration (but RESUMABLE_DIFFS), except that
    trainer.episodes may grow (check_extended_budget)."""
    now = flat_config(cfg)
    for key in sorted(set(now) | set(saved_config)):
        if key.startswith(RESUMABLE_DIFFS):
            continue
        if key == BUDGET and key in saved_config and now.get(key) != saved_config[key]:
            check_extended_budget(saved_config[key], cfg)
            continue
        if key not in saved_config and ADDED_SETTINGS.get(key, ()) == now[key]:
            continue  # added since that checkpoint, at the value runs had before it
        if key not in saved_config:
            raise ConfigError(
                f"{key}={now[key]!r}: not in the checkpoint's configuration; "
                "a resumed run must use the same configuration"
            )
        if now.get(key) != saved_config[key]:
            raise ConfigError(
                f"{key}={now.get(key)!r}: differs from the checkpoint's {saved_config[key]!r}; "
                "a resumed run must use the same configuration"
            )


def check_extended_budget(saved_episodes: int, cfg) -> None:
    """A run trained on past its budget: trainer.episodes may grow on resume when nothing the run
    has done depends on it, so that the resumed run ends exactly like one given the larger budget
    from the start. Besides the loop's end (and the progress bar's total) only the learning-rate
    schedule reads it (optim.lr_decay_*: its decay starts at lr_decay_from x trainer.episodes)."""
    episodes = int(cfg.trainer.episodes)
    if episodes < int(saved_episodes):
        raise ConfigError(
            f"{BUDGET}={episodes}: below the checkpoint's {saved_episodes}; a resumed run may"
            " only extend its budget"
        )
    if decays(cfg.optim):
        raise ConfigError(
            f"{BUDGET}={episodes}: differs from the checkpoint's {saved_episodes}, and with"
            f" optim.lr_decay_to={cfg.optim.lr_decay_to} the learning-rate schedule depends on"
            " it; a resumed run with a decaying rate must keep its budget"
        )


def record_budget(run_dir: str | Path, saved_config: dict, cfg) -> None:
    """A run trained on past its budget says so in its dir, as if it had been started with it
    (which it ends exactly like): trainer.episodes in config.resolved.yaml and .hydra/config.yaml
    set to the new budget, `trainer.episodes=<new>` in .hydra/overrides.yaml (what report.py
    labels its configuration by). Nothing when the budget is unchanged."""
    episodes = int(cfg.trainer.episodes)
    if saved_config.get(BUDGET) in (None, episodes):
        return
    run_dir = Path(run_dir)
    for name in (RESOLVED, ".hydra/config.yaml"):
        path = run_dir / name
        if path.is_file():
            config = OmegaConf.load(path)
            OmegaConf.update(config, BUDGET, episodes)
            with atomic_open(path) as fh:
                fh.write(OmegaConf.to_yaml(config))
    path = run_dir / ".hydra" / "overrides.yaml"
    if path.is_file():
        kept = [o for o in OmegaConf.load(path) if override_key(str(o)) != BUDGET]
        with atomic_open(path) as fh:
            fh.write(OmegaConf.to_yaml(OmegaConf.create([*kept, f"{BUDGET}={episodes}"])))


def _buffer_state(buffer) -> dict:
    """The buffer's state with the storage's unwritten rows zeroed: LazyTensorStorage allocates
    them with torch.empty, so they would carry arbitrary (possibly non-finite) bytes."""
    storage = buffer.storage
    if storage.initialized and len(storage) < storage.max_size:
        storage._storage[len(storage) :].zero_()  # rows never sampled, overwritten when written
    return buffer.state_dict()


def save_checkpoint(folder: str | Path, state: dict[str, Any], filename: str = FILENAME) -> Path:
    """folder/filename written atomically (temp file + rename); also the population's and the
    SB3 peer's checkpoints."""
    path = Path(folder) / filename
    with atomic_open(path, "wb") as fh:
        torch.save(state, fh)
    return path


def global_rngs() -> dict:
    """torch's, numpy's and python's global RNG states, as plain data (every checkpoint's)."""
    return {
        "torch": torch.get_rng_state(),
        "numpy": _numpy_rng_data(np.random.get_state()),
        "python": _python_rng_data(random.getstate()),
    }


def set_global_rngs(rng: dict) -> None:
    """Set the global RNGs from global_rngs()'s entries of `rng`."""
    torch.set_rng_state(rng["torch"])
    np.random.set_state(_numpy_rng_state(rng["numpy"]))
    random.setstate(_python_rng_state(rng["python"]))


def restore_counters(counters, saved: dict) -> None:
    """Set a Counters dataclass from its checkpointed dict, each value checked against its
    field's declared type."""
    for key, value in saved.items():
        _check_counter(counters, key, value)
        setattr(counters, key, value)


def load_data(run_dir: str | Path, filename: str, keys: tuple[str, ...]) -> dict[str, Any]:
    """run_dir/filename loaded as plain data (weights_only: no code runs), with `keys`; any
    problem is one ConfigError naming trainer.resume."""
    folder = Path(run_dir)
    if not folder.is_dir():
        raise ConfigError(f"trainer.resume={run_dir}: no such run dir")
    path = folder / filename
    if not path.is_file():
        raise ConfigError(f"trainer.resume={run_dir}: no {filename} in that run dir")
    try:
        with warnings.catch_warnings():  # e.g. torch's note on a TorchScript archive
            warnings.simplefilter("ignore")
            state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # a truncated file, a foreign pickle, an object that is not data
        reason = load_refusal(err)
        if "it names" in reason:  # also what a checkpoint of an older rlsmc gets
            reason += "; checkpoints of rlsmc before plain-data checkpoints cannot be resumed"
        raise ConfigError(f"trainer.resume={run_dir}: corrupt {filename} ({reason})") from None
    missing = [k for k in keys if not isinstance(state, dict) or k not in state]
    if missing:
        raise ConfigError(
            f"trainer.resume={run_dir}: corrupt {filename} (no {missing[0]!r}; not written by"
            " rlsmc's training)"
        )
    return state


def load_checkpoint(run_dir: str | Path) -> dict[str, Any]:
    state = load_data(run_dir, FILENAME, KEYS)
    check_dicts(state, ("config", "counters", "best", "rng"), run_dir, FILENAME)
    return state


def check_dicts(state: dict, keys: tuple[str, ...], run_dir: str | Path, filename: str) -> None:
    """state[key] is a dict for each of `keys`, else a ConfigError naming trainer.resume."""
    for key in keys:
        if not isinstance(state[key], dict):
            raise ConfigError(
                f"trainer.resume={run_dir}: corrupt {filename} ({key!r} is a"
                f" {type(state[key]).__name__}, not a dict)"
            )


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _check_counter(counters, key: str, value: Any) -> None:
    """`value` fits the counter's declared type (Counters' annotation, not its current value:
    best_validation is None until the first selection evaluation, a list after it)."""
    fields = {f.name: str(f.type) for f in dataclasses.fields(counters)}
    if key not in fields:
        raise KeyError(f"counters.{key}")
    declared = fields[key]
    if value is None:
        ok = "None" in declared
    elif declared.startswith("list"):
        ok = isinstance(value, list) and all(_is_number(v) for v in value)
    else:
        ok = _is_number(value)
    if not ok:
        raise TypeError(f"counters.{key}: {type(value).__name__} does not fit {declared}")


def _check_best(best: dict, actor: dict) -> None:
    """`best` holds nothing or the weights of this very actor ({"actor": state dict})."""
    if set(best) - {"actor"}:
        raise KeyError(f"best.{sorted(set(best) - {'actor'})[0]}")
    weights = best.get("actor", actor)
    same = isinstance(weights, dict) and set(weights) == set(actor)
    for k, want in actor.items() if same else ():
        got = weights[k]
        same = same and isinstance(got, torch.Tensor) and got.shape == want.shape
        same = same and got.dtype == want.dtype
    if not same:
        raise ValueError("best.actor: not the weights of this run's actor")


# -- the non-plain items, as plain data and back -------------------------------------------------
def _tensordict_data(td: TensorDictBase) -> dict:
    """A TensorDict as its batch size and a nested dict of tensors."""
    return {"batch_size": list(td.batch_size), "tensors": td.to_dict()}


def _tensordict_from_data(data: dict) -> TensorDictBase:
    return TensorDict(data["tensors"], batch_size=list(data["batch_size"]), device="cpu")


def _numpy_rng_data(state: tuple) -> dict:
    """np.random.get_state(): ('MT19937', uint32 key[624], pos, has_gauss, cached_gaussian)."""
    name, key, pos, has_gauss, cached = state
    return {
        "bit_generator": str(name),
        "key": torch.from_numpy(np.asarray(key, dtype=np.int64)),
        "pos": int(pos),
        "has_gauss": int(has_gauss),
        "cached_gaussian": float(cached),
    }


def _numpy_rng_state(data: dict) -> tuple:
    key = data["key"]
    if not isinstance(key, torch.Tensor) or key.dtype != torch.int64 or key.ndim != 1:
        raise TypeError("rng.numpy.key: must be a 1-d int64 tensor")
    return (
        str(data["bit_generator"]),
        key.numpy().astype(np.uint32),
        int(data["pos"]),
        int(data["has_gauss"]),
        float(data["cached_gaussian"]),
    )


def _python_rng_data(state: tuple) -> dict:
    """random.getstate(): (version, 625 ints, gauss_next)."""
    version, internal, gauss_next = state
    return {"version": int(version), "internal": list(internal), "gauss_next": gauss_next}


def _python_rng_state(data: dict) -> tuple:
    internal = data["internal"]
    if not isinstance(internal, list) or not all(type(v) is int for v in internal):
        raise TypeError("rng.python.internal: must be a list of ints")
    gauss = data["gauss_next"]
    return (int(data["version"]), tuple(internal), None if gauss is None else float(gauss))
