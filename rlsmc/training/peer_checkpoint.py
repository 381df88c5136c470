"""A Stable-Baselines3 peer's checkpoint (peer_checkpoint.pt in its run dir): what SB3 itself
would need to go on (the policy with its targets, the Adam states, SAC's entropy coefficient, the
filled part of the replay buffer, SB3's counters and last observation), the batched env's carrier
and generator, our counters and kept actor, and every RNG (torch, numpy, python: SB3 samples its
batches and random warm-up actions from them, and the action space's own generator). Plain data
(torch.load(weights_only=True), like rlsmc/training/checkpoint.py: a checkpoint from someone
else's run dir can set numbers, never run code), written atomically, loaded with one-line errors.

Taken between two of SB3's `learn` calls (rlsmc/training/peers.py trains in chunks of whole
vector steps), where SB3 holds no half-done step: a resumed peer run ends bit for bit like the
uninterrupted one (tests/test_peer_resume.py)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import torch

from rlsmc.runtime.errors import ConfigError
from rlsmc.runtime.hparams import flat_config
from rlsmc.runtime.io import first_line
from rlsmc.training.checkpoint import (
    _check_best,
    _tensordict_data,
    _tensordict_from_data,
    check_dicts,
    global_rngs,
    load_data,
    restore_counters,
    save_checkpoint,
    set_global_rngs,
)

FILENAME = "peer_checkpoint.pt"
KEYS = ("config", "policy", "optimizers", "sb3", "replay", "env", "counters", "best", "rng")
# SB3's replay-buffer arrays ([buffer_size, n_envs, ...]); next_observations is None when
# optimize_memory_usage.
REPLAY_ARRAYS = ("observations", "next_observations", "actions", "rewards", "dones", "timeouts")


def _optimizers(model) -> dict:
    """The model's optimizers by name: actor and critic, and SAC's entropy coefficient's."""
    out = {"actor": model.actor.optimizer, "critic": model.critic.optimizer}
    if getattr(model, "ent_coef_optimizer", None) is not None:
        out["ent_coef"] = model.ent_coef_optimizer
    return out


def _replay_state(buffer) -> dict:
    """The buffer's filled rows only (it is allocated at its full size, 10^6 by default)."""
    rows = buffer.buffer_size if buffer.full else buffer.pos
    arrays = {
        name: torch.from_numpy(np.ascontiguousarray(getattr(buffer, name)[:rows]))
        for name in REPLAY_ARRAYS
        if getattr(buffer, name, None) is not None
    }
    return {"pos": int(buffer.pos), "full": bool(buffer.full), "arrays": arrays}


def _restore_replay(buffer, state: dict) -> None:
    rows = buffer.buffer_size if state["full"] else int(state["pos"])
    names = {n for n in REPLAY_ARRAYS if getattr(buffer, n, None) is not None}
    if set(state["arrays"]) != names:
        raise KeyError(f"replay.arrays: {sorted(state['arrays'])}, not {sorted(names)}")
    for name in names:
        array, saved = getattr(buffer, name), state["arrays"][name].numpy()
        if saved.shape != (rows, *array.shape[1:]) or saved.dtype != array.dtype:
            raise ValueError(f"replay.arrays.{name}: {saved.dtype}{list(saved.shape)} does not fit")
        array[:rows] = saved
    buffer.pos, buffer.full = int(state["pos"]), bool(state["full"])


def peer_state(cfg, model, venv, counters, best: dict) -> dict:
    """Everything a resumed peer run needs to continue bit for bit (`model`: the SB3 TD3 or SAC,
    `venv`: its BatchedPlantVecEnv, `counters`: rlsmc.training.progress.Counters)."""
    sb3 = {
        "num_timesteps": int(model.num_timesteps),
        "n_updates": int(model._n_updates),  # TD3 updates its actor every policy_delay of them
        "episode_num": int(model._episode_num),
        "last_obs": torch.from_numpy(np.array(model._last_obs)),
        "last_episode_starts": torch.from_numpy(np.array(model._last_episode_starts)),
    }
    if getattr(model, "log_ent_coef", None) is not None:
        sb3["log_ent_coef"] = model.log_ent_coef.detach().cpu().clone()
    carrier, env_rng = venv.get_state()
    return {
        "config": flat_config(cfg),
        "policy": model.policy.state_dict(),
        "optimizers": {k: opt.state_dict() for k, opt in _optimizers(model).items()},
        "sb3": sb3,
        "replay": _replay_state(model.replay_buffer),
        "env": {"carrier": _tensordict_data(carrier.cpu().clone()), "rng": env_rng},
        "counters": dataclasses.asdict(counters),
        "best": best,
        "rng": {
            **global_rngs(),
            "action_space": model.action_space.np_random.bit_generator.state,
        },
    }


def restore_peer(state: dict, model, venv, counters, run_dir: str | Path) -> None:
    """Load `state` (peer_state's) into the model, env, counters and RNGs. A state that does not
    fit this run (other networks or shapes, missing entries, values of the wrong type) is a
    ConfigError naming trainer.resume."""
    try:
        restore_counters(counters, state["counters"])
        _check_best(state["best"], model.actor.state_dict())
        model.policy.load_state_dict(state["policy"])
        optimizers = _optimizers(model)
        if set(state["optimizers"]) != set(optimizers):
            raise KeyError(f"optimizers: {sorted(state['optimizers'])}")
        for name, opt in optimizers.items():
            opt.load_state_dict(state["optimizers"][name])
        sb3 = state["sb3"]
        if getattr(model, "log_ent_coef", None) is not None:
            with torch.no_grad():
                model.log_ent_coef.copy_(sb3["log_ent_coef"])
        last_obs = sb3["last_obs"].numpy()
        if last_obs.shape != (venv.num_envs, *model.observation_space.shape):
            raise ValueError(f"sb3.last_obs: shape {list(last_obs.shape)} does not fit")
        model.num_timesteps = int(sb3["num_timesteps"])
        model._n_updates = int(sb3["n_updates"])
        model._episode_num = int(sb3["episode_num"])
        model._last_obs = last_obs.copy()
        model._last_episode_starts = sb3["last_episode_starts"].numpy().astype(bool)
        _restore_replay(model.replay_buffer, state["replay"])
        env = state["env"]
        venv.set_state(_tensordict_from_data(env["carrier"]), env["rng"])
        rng = state["rng"]
        set_global_rngs(rng)
        model.action_space.np_random.bit_generator.state = rng["action_space"]
    except Exception as err:  # a crafted or foreign state: one line, not a traceback
        raise ConfigError(
            f"trainer.resume={run_dir}: corrupt {FILENAME} (does not fit this run:"
            f" {type(err).__name__}: {first_line(err, 100)})"
        ) from None


def save_peer_checkpoint(folder: str | Path, state: dict) -> Path:
    return save_checkpoint(folder, state, FILENAME)


def load_peer_checkpoint(run_dir: str | Path) -> dict:
    state = load_data(run_dir, FILENAME, KEYS)
    check_dicts(state, tuple(k for k in KEYS if k != "policy"), run_dir, FILENAME)
    return state
