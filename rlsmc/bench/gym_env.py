"""The paper's plant as a gymnasium env (one copy), for Stable-Baselines3: the same
CoupledPlants simulation, reward, bound and horizon as CoupledPlantEnv at B = 1."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import torch

from rlsmc.env import observe, step_reward


class PlantGym(gym.Env):
    def __init__(self, loop, env_cfg, action_bound: float = 10.0) -> None:
        self.loop, self.cfg = loop, env_cfg
        n = loop.order
        self.q = torch.tensor(list(env_cfg.q), dtype=loop.dtype)
        self.features = list(env_cfg.features)
        obs_dim = observe(loop, self.features, torch.zeros(1), torch.zeros(1, 2, n)).shape[-1]
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (obs_dim,), np.float32)
        # SB3's DDPG needs a bounded action space (its actor squashes into it).
        self.action_space = gym.spaces.Box(-action_bound, action_bound, (1,), np.float32)

    def _obs(self) -> np.ndarray:
        return observe(self.loop, self.features, self.t, self.X)[0].numpy()

    def reset(self, seed=None, options=None):
        super().reset(seed=seed)
        x0 = torch.tensor(list(self.cfg.x0), dtype=self.loop.dtype)
        self.X = torch.stack([x0, x0]).unsqueeze(0)
        self.t = torch.zeros(1, dtype=self.loop.dtype)
        self.k = 0
        return self._obs(), {}

    def step(self, action):
        u1 = torch.as_tensor(action, dtype=self.loop.dtype).reshape(1)
        self.t, self.X = self.loop.step(self.t, self.X, u1)
        self.k += 1
        reward = float(step_reward(self.loop.error(self.X), u1, self.q, float(self.cfg.q_u))[0])
        bound = self.cfg.bound
        terminated = bound is not None and reward < float(bound)
        truncated = self.k >= int(self.cfg.horizon) and not terminated
        return self._obs(), reward, terminated, truncated, {}
