"""The batched TorchRL environment over the coupled plants (paper Fig. 2).

One env holds B independent copies (batch_size=[B]) of the pair (original plant, simplified
closed loop). Action: u1 of shape [B, 1]. Observation: the error e = x − x̂ (optionally with x, x̂,
the reference and t, in the order given by `features`). Reward at the next sample:
r_k = −Σ q_i e_i(k+1)² − q_u u1(k)² (paper eq. 20). Episodes are truncated after `horizon`
samples and terminated when the reward (bound_on=step, paper Sec. V text) or the running return
(bound_on=return, paper Algorithm 1) falls below `bound`, or when the plant diverges.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import torch
from tensordict import TensorDict, TensorDictBase
from torch import Tensor
from torchrl.data import Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from rlsmc.coupled import ORIGINAL, SIMPLIFIED, CoupledPlants
from rlsmc.uncertainty import draw_parameters

FEATURES = ("e", "x", "x_hat", "ref", "t")
BOUND_ON = ("step", "return")


def observation_layout(features: Sequence[str], order: int) -> list[str]:
    """Names of the observation's columns, in order."""
    names: list[str] = []
    for feat in features:
        if feat == "t":
            names.append("t")
        elif feat == "ref":
            names += ["ref"] + [f"ref_d{k}" for k in range(1, order + 1)]
        else:
            names += [f"{feat}{i}" for i in range(1, order + 1)]
    return names


def observe(
    plants: CoupledPlants,
    features: Sequence[str],
    t: Tensor,
    X: Tensor,
    generator: torch.Generator | None = None,
) -> Tensor:
    """The observation for state (t [B], X [B, 2, n]) as a float32 tensor [B, obs_dim].

    e and x come from the measured x (uncertainty.noise_std, noise drawn from `generator`);
    x̂, the reference and t are exact."""
    x = plants.uncertainty.measure(X[..., ORIGINAL, :], generator)
    parts = []
    for feat in features:
        if feat == "e":
            parts.append(x - X[..., SIMPLIFIED, :])
        elif feat == "x":
            parts.append(x)
        elif feat == "x_hat":
            parts.append(X[..., SIMPLIFIED, :])
        elif feat == "ref":
            parts.append(plants.smc.reference.derivatives(t, plants.order))
        elif feat == "t":
            parts.append(t.unsqueeze(-1))
    return torch.cat(parts, dim=-1).to(torch.float32)


def step_reward(e: Tensor, u1: Tensor, q: Tensor, q_u: float) -> Tensor:
    """r = −Σ q_i e_i² − q_u u1² (paper eq. 20); e [B, n], u1 [B] -> [B]."""
    return -(q * e**2).sum(-1) - q_u * u1**2


class CoupledPlantEnv(EnvBase):
    """TorchRL env over `CoupledPlants`; the plant state stays float64, the observation float32."""

    def __init__(
        self,
        plants: CoupledPlants,
        batch_size: int,
        horizon: int,
        q: Sequence[float],
        q_u: float,
        bound: float | None,
        bound_on: Literal["step", "return"],
        x0: Sequence[float],
        xhat0: Sequence[float] | None = None,
        x0_box: tuple[Sequence[float], Sequence[float]] | None = None,
        features: Sequence[str] = ("e",),
        divergence_bound: float = 1e3,
        device: str | torch.device = "cpu",
    ) -> None:
        super().__init__(batch_size=torch.Size([batch_size]), device=device)
        n = plants.order
        self.plants, self.horizon, self.bound, self.bound_on = plants, horizon, bound, bound_on
        self.features = tuple(features)
        self.q = torch.tensor(list(q), dtype=plants.dtype)
        self.q_u = float(q_u)
        self.divergence_bound = float(divergence_bound)
        self.x0 = torch.tensor(list(x0), dtype=plants.dtype)
        self.xhat0 = None if xhat0 is None else torch.tensor(list(xhat0), dtype=plants.dtype)
        self.x0_box = (
            None
            if x0_box is None
            else tuple(torch.tensor(list(b), dtype=plants.dtype) for b in x0_box)
        )
        self.rng = torch.Generator().manual_seed(0)
        # Per-episode randomisation of the truth (uncertainty.randomise): the draws travel in the
        # tensordict ("plant_params" [B, k]), so a saved carrier resumes the same episodes.
        self.ranges = dict(plants.uncertainty.randomise)
        obs_dim = len(observation_layout(self.features, n))
        B = (batch_size,)
        extra = {}
        if self.ranges:
            extra["plant_params"] = Unbounded(
                shape=(*B, len(self.ranges)), dtype=plants.dtype, device=device
            )
        self.observation_spec = Composite(
            **extra,
            observation=Unbounded(shape=(*B, obs_dim), dtype=torch.float32, device=device),
            state=Unbounded(shape=(*B, 2, n), dtype=plants.dtype, device=device),
            time=Unbounded(shape=(*B, 1), dtype=plants.dtype, device=device),
            episode_return=Unbounded(shape=(*B, 1), dtype=torch.float32, device=device),
            step_count=Unbounded(shape=(*B, 1), dtype=torch.int64, device=device),
            diverged=Unbounded(shape=(*B, 1), dtype=torch.bool, device=device),
            shape=B,
            device=device,
        )
        self.action_spec = Unbounded(shape=(*B, 1), dtype=torch.float32, device=device)
        self.reward_spec = Unbounded(shape=(*B, 1), dtype=torch.float32, device=device)
        flag = Categorical(2, shape=(*B, 1), dtype=torch.bool, device=device)
        self.done_spec = Composite(
            done=flag.clone(),
            terminated=flag.clone(),
            truncated=flag.clone(),
            shape=B,
            device=device,
        )

    # -- initial states -------------------------------------------------------------------------
    def initial_states(self, count: int) -> Tensor:
        """Stacked initial states [count, 2, n]: x0 fixed or from the box; x̂0 = x0 unless set."""
        if self.x0_box is None:
            x0 = self.x0.expand(count, -1)
        else:
            low, high = self.x0_box
            u = torch.rand(count, low.shape[0], generator=self.rng, dtype=low.dtype)
            x0 = low + (high - low) * u
        xhat0 = x0 if self.xhat0 is None else self.xhat0.expand(count, -1)
        return torch.stack([x0, xhat0], dim=-2).to(self.device)

    def _reset(self, tensordict: TensorDictBase | None, **kwargs) -> TensorDictBase:
        B = self.batch_size[0]
        mask = None if tensordict is None else tensordict.get("_reset", None)
        X = self.initial_states(B)
        t = torch.zeros(B, dtype=self.plants.dtype, device=self.device)
        ret = torch.zeros(B, 1, device=self.device)
        steps = torch.zeros(B, 1, dtype=torch.int64, device=self.device)
        if mask is not None and tensordict is not None and "state" in tensordict.keys():
            keep = ~mask.reshape(B)
            X = torch.where(keep[:, None, None], tensordict["state"], X)
            t = torch.where(keep, tensordict["time"].reshape(B), t)
            ret = torch.where(keep[:, None], tensordict["episode_return"], ret)
            steps = torch.where(keep[:, None], tensordict["step_count"], steps)
        false = torch.zeros(B, 1, dtype=torch.bool, device=self.device)
        extra = {}
        if self.ranges:
            draws = draw_parameters(self.ranges, B, self.rng, self.plants.dtype)
            P = torch.stack(list(draws.values()), dim=-1).to(self.device)
            if mask is not None and tensordict is not None and "plant_params" in tensordict.keys():
                P = torch.where(~mask.reshape(B, 1), tensordict["plant_params"], P)
            extra["plant_params"] = P
        return TensorDict(
            {
                **extra,
                "observation": observe(self.plants, self.features, t, X, self.rng),
                "state": X,
                "time": t.unsqueeze(-1),
                "episode_return": ret,
                "step_count": steps,
                "diverged": false,
                "done": false.clone(),
                "terminated": false.clone(),
                "truncated": false.clone(),
            },
            batch_size=self.batch_size,
            device=self.device,
        )

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        X, t = tensordict["state"], tensordict["time"].squeeze(-1)
        u1 = tensordict["action"].squeeze(-1).to(self.plants.dtype)
        u1_finite = torch.nan_to_num(u1, nan=0.0, posinf=0.0, neginf=0.0)
        extra, stacked = {}, None
        if self.ranges:
            P = tensordict["plant_params"]
            extra["plant_params"] = P
            stacked = self.plants.randomised(dict(zip(self.ranges, P.unbind(-1), strict=True)))
        t_next, X_next = self.plants.step(t, X, u1_finite, plants=stacked)
        # Divergence: a non-finite or out-of-bound state or action ends that episode; the stored
        # transition is made finite so nothing non-finite reaches the buffer or the weights.
        bad_state = ~torch.isfinite(X_next).all(-1).all(-1) | (
            X_next.abs().amax((-2, -1)) > self.divergence_bound
        )
        diverged = bad_state | ~torch.isfinite(u1)
        lim = self.divergence_bound
        X_next = torch.where(diverged[:, None, None], X_next.nan_to_num(lim, lim, -lim), X_next)
        X_next = X_next.clamp(-lim, lim)
        e = self.plants.error(X_next)
        # A diverged env's action is penalised at most at the bound, so q_u·u1² stays finite.
        u1_cost = torch.where(diverged, u1_finite.clamp(-lim, lim), u1_finite)
        reward = step_reward(e, u1_cost, self.q, self.q_u)
        ret = tensordict["episode_return"].squeeze(-1).to(self.plants.dtype) + reward
        steps = tensordict["step_count"] + 1
        terminated = diverged.clone()
        if self.bound is not None:
            reading = reward if self.bound_on == "step" else ret
            terminated |= reading < self.bound
        truncated = (steps.squeeze(-1) >= self.horizon) & ~terminated
        return TensorDict(
            {
                **extra,
                "observation": observe(self.plants, self.features, t_next, X_next, self.rng),
                "state": X_next,
                "time": t_next.unsqueeze(-1),
                "episode_return": ret.unsqueeze(-1).float(),
                "step_count": steps,
                "diverged": diverged.unsqueeze(-1),
                "reward": reward.unsqueeze(-1).float(),
                "done": (terminated | truncated).unsqueeze(-1),
                "terminated": terminated.unsqueeze(-1),
                "truncated": truncated.unsqueeze(-1),
            },
            batch_size=self.batch_size,
            device=self.device,
        )

    def _set_seed(self, seed: int | None) -> None:
        self.rng = torch.Generator().manual_seed(0 if seed is None else int(seed))


def make_env(cfg, plants: CoupledPlants, device: str | torch.device = "cpu") -> CoupledPlantEnv:
    """The batched env from the `env` node (reward, horizon, bound, initial states, features)."""
    from rlsmc.errors import ConfigError

    n = plants.order
    if not isinstance(cfg.horizon, int) or cfg.horizon < 1:
        raise ConfigError(f"env.horizon={cfg.horizon}: must be an integer >= 1")
    if not isinstance(cfg.batch_size, int) or cfg.batch_size < 1:
        raise ConfigError(f"env.batch_size={cfg.batch_size}: must be an integer >= 1")
    q = [float(v) for v in cfg.q]
    if len(q) != n or any(v < 0 for v in q):
        raise ConfigError(f"env.q={q}: needs {n} weights, each >= 0")
    if float(cfg.q_u) < 0:
        raise ConfigError(f"env.q_u={cfg.q_u}: must be >= 0")
    if cfg.bound_on not in BOUND_ON:
        raise ConfigError(f"env.bound_on={cfg.bound_on!r}: must be 'step' or 'return'")
    for key in ("x0", "xhat0", "x0_low", "x0_high"):
        value = cfg.get(key)
        if value is not None and len(value) != n:
            raise ConfigError(f"env.{key}={list(value)}: needs {n} values, one per state")
    box = None
    if cfg.x0_low is not None or cfg.x0_high is not None:
        if cfg.x0_low is None or cfg.x0_high is None:
            raise ConfigError("env.x0_low/x0_high: set both or neither")
        if any(lo > hi for lo, hi in zip(cfg.x0_low, cfg.x0_high, strict=True)):
            raise ConfigError(f"env.x0_low={list(cfg.x0_low)}: must be <= env.x0_high")
        box = (list(cfg.x0_low), list(cfg.x0_high))
    bad = [f for f in cfg.features if f not in FEATURES]
    if bad or not len(cfg.features):
        raise ConfigError(f"env.features={list(cfg.features)}: each must be one of {FEATURES}")
    if not float(cfg.divergence_bound) > 0:
        raise ConfigError(f"env.divergence_bound={cfg.divergence_bound}: must be > 0")
    return CoupledPlantEnv(
        plants,
        batch_size=cfg.batch_size,
        horizon=cfg.horizon,
        q=q,
        q_u=float(cfg.q_u),
        bound=None if cfg.bound is None else float(cfg.bound),
        bound_on=cfg.bound_on,
        x0=list(cfg.x0),
        xhat0=None if cfg.xhat0 is None else list(cfg.xhat0),
        x0_box=box,
        features=list(cfg.features),
        divergence_bound=float(cfg.divergence_bound),
        device=device,
    )
