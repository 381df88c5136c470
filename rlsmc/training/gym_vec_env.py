"""env.batch_size copies of the coupled plants as ONE Stable-Baselines3 VecEnv: the batched
TorchRL env (rlsmc/training/env.py) stepped for all copies in one call, where a DummyVecEnv of
B PlantGyms pays the per-call cost of the transition once per copy. The same episodes as our
trainer's env with the same seed (its draws, bound, horizon, divergence, partial resets);
SB3's conventions on top: auto-reset, `terminal_observation` and `TimeLimit.truncated` in the
infos of ended copies, and Monitor's `episode` record. Needs stable-baselines3."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3.common.vec_env import VecEnv

from rlsmc.training.env import CoupledPlantEnv


class BatchedPlantVecEnv(VecEnv):
    """`env`: the TorchRL env of B copies; actions are u1 ∈ [−action_bound, action_bound]."""

    render_mode = None

    def __init__(self, env: CoupledPlantEnv, action_bound: float) -> None:
        self.env = env
        B = int(env.batch_size[0])
        obs_dim = env.observation_spec["observation"].shape[-1]
        obs_space = gym.spaces.Box(-np.inf, np.inf, (obs_dim,), np.float32)
        act_space = gym.spaces.Box(-action_bound, action_bound, (1,), np.float32)
        super().__init__(B, obs_space, act_space)
        self._carrier = None
        self._actions: np.ndarray | None = None
        self._seed: int | None = None

    def seed(self, seed: int | None = None) -> list[int | None]:
        """One seed for the env's generator (all copies draw from it, as in our trainer)."""
        self._seed = seed
        return [seed] * self.num_envs

    def reset(self) -> np.ndarray:
        if self._seed is not None:
            self.env.set_seed(int(self._seed))
            self._seed = None
        self._carrier = self.env.reset()
        return self._carrier["observation"].numpy().copy()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions, dtype=np.float32).reshape(self.num_envs, 1)

    def step_wait(self):
        td = self._carrier
        td.set("action", torch.from_numpy(self._actions))
        step_td, self._carrier = self.env.step_and_maybe_reset(td)
        nxt = step_td["next"]
        B = self.num_envs
        dones = nxt["done"].reshape(B).numpy().copy()
        infos: list[dict] = [{} for _ in range(B)]
        if dones.any():
            truncated = (nxt["truncated"] & ~nxt["terminated"]).reshape(B)
            ret = nxt["episode_return"].reshape(B).double()
            length = nxt["step_count"].reshape(B)
            for i in np.flatnonzero(dones):
                infos[i] = {
                    "terminal_observation": nxt["observation"][i].numpy().copy(),
                    "TimeLimit.truncated": bool(truncated[i]),
                    "episode_return": float(ret[i]),
                    "diverged": bool(nxt["diverged"][i]),
                    "episode": {"r": float(ret[i]), "l": int(length[i]), "t": 0.0},
                }
        obs = self._carrier["observation"].numpy().copy()
        rewards = nxt["reward"].reshape(B).numpy().astype(np.float32)
        return obs, rewards, dones, infos

    def get_state(self):
        """(carrier, generator state): what the next step continues from (a checkpoint's)."""
        if self._carrier is None:
            raise RuntimeError("BatchedPlantVecEnv.get_state: before the first reset")
        return self._carrier, self.env.rng.get_state()

    def set_state(self, carrier, rng_state: torch.Tensor) -> None:
        """Continue from get_state's (carrier, generator state); a pending seed is dropped."""
        self._carrier = carrier.to(self.env.device)
        self.env.rng.set_state(rng_state)
        self._seed = None

    def close(self) -> None:
        pass

    def get_attr(self, attr_name: str, indices=None) -> list:
        return [getattr(self, attr_name)] * len(self._indices(indices))

    def set_attr(self, attr_name: str, value, indices=None) -> None:
        setattr(self, attr_name, value)

    def env_method(self, method_name: str, *args, indices=None, **kwargs) -> list:
        raise AttributeError(f"BatchedPlantVecEnv: no per-copy method {method_name!r}")

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False] * len(self._indices(indices))

    def _indices(self, indices) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        return [indices] if isinstance(indices, int) else list(indices)
