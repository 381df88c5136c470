"""The coupled plants as a gymnasium env (one copy), for other RL libraries (Stable-Baselines3):
the same pieces as the TorchRL env — initial states (x0, x̂0, box), per-episode truth
randomisation, per-episode references (env.reference_draws), uncertainty models, observation
and THE transition (reward, bound, horizon,
divergence) — so a peer trains on exactly what our agent trains on. Needs `gymnasium`."""

from __future__ import annotations

from typing import ClassVar

import gymnasium as gym
import numpy as np
import torch

from rlsmc.dynamics.reference_draws import reference_family_of
from rlsmc.dynamics.uncertainty import draw_parameters
from rlsmc.sim.coupled import CoupledPlants
from rlsmc.sim.observation import observe
from rlsmc.sim.starts import Starts
from rlsmc.sim.transition import EpisodeRules, transition


class PlantGym(gym.Env):
    """`loop`: the coupled plants (rlsmc.sim.physics.make_loop); `env_cfg`: the `env` node."""

    metadata: ClassVar[dict] = {"render_modes": []}

    def __init__(self, loop: CoupledPlants, env_cfg, action_bound: float = 10.0) -> None:
        self.loop, self.cfg = loop, env_cfg
        n, dtype = loop.order, loop.dtype
        self.features = list(env_cfg.features)
        self.rules = EpisodeRules.make(
            env_cfg.q,
            env_cfg.q_u,
            env_cfg.horizon,
            env_cfg.bound,
            env_cfg.bound_on,
            env_cfg.divergence_bound,
            dtype,
            float(env_cfg.error_power),
        )
        box = None
        if env_cfg.get("x0_low") is not None and env_cfg.get("x0_high") is not None:
            box = (list(env_cfg.x0_low), list(env_cfg.x0_high))
        self.starts = Starts(env_cfg.x0, env_cfg.get("xhat0"), box, dtype)
        self.ranges = dict(loop.uncertainty.randomise)
        self.references = reference_family_of(env_cfg.get("reference_draws"), loop.smc.reference)
        self.reference = None
        self.rng = torch.Generator().manual_seed(0)
        obs_dim = observe(loop, self.features, torch.zeros(1), torch.zeros(1, 2, n)).shape[-1]
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (obs_dim,), np.float32)
        # SB3's DDPG/TD3/SAC need a bounded action space (their actors squash into it).
        self.action_space = gym.spaces.Box(-action_bound, action_bound, (1,), np.float32)

    def _obs(self) -> np.ndarray:
        obs = observe(
            self.loop, self.features, self.t, self.X, self.rng, self.reference, self.d_hat
        )
        return obs[0].numpy()

    def reset(self, seed=None, options=None):
        super().reset(seed=seed)
        if seed is not None:
            self.rng = torch.Generator().manual_seed(int(seed))
        self.X = self.starts.draw(1, self.rng)
        self.stacked = None
        if self.ranges:
            draws = draw_parameters(self.ranges, 1, self.rng, self.loop.dtype)
            self.stacked = self.loop.randomised(draws)
        if self.references is not None:
            self.reference = self.references.reference(
                self.references.draw(1, self.rng, self.loop.dtype)
            )
        self.t = torch.zeros(1, dtype=self.loop.dtype)
        self.ret = torch.zeros(1, dtype=self.loop.dtype)
        self.steps = torch.zeros(1, dtype=torch.int64)
        self.d_hat = None  # zero at an episode's start
        return self._obs(), {}

    def step(self, action):
        u1 = torch.as_tensor(np.asarray(action, dtype=np.float64)).reshape(1).to(self.loop.dtype)
        s = transition(
            self.loop,
            self.rules,
            self.t,
            self.X,
            u1,
            self.ret,
            self.steps,
            stacked=self.stacked,
            reference=self.reference,
            estimate="d_hat" in self.features,
        )
        self.t, self.X, self.ret, self.steps, self.d_hat = s.t, s.X, s.ret, s.steps, s.d_hat
        info = {"diverged": bool(s.diverged[0]), "episode_return": float(s.ret[0])}
        return self._obs(), float(s.reward[0]), bool(s.terminated[0]), bool(s.truncated[0]), info
