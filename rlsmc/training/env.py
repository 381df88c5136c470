"""The batched TorchRL environment over the coupled plants (paper Fig. 2).

One env holds B independent copies (batch_size=[B]) of the pair (original plant, simplified
closed loop). Action: u1 of shape [B, 1]. Observation: the error e = x − x̂ (optionally with x,
x̂, the reference, t, û and the uncertainty estimate d_hat, in the order given by `features`).
Reward at the next sample: r_k = −Σ q_i |e_i(k+1)|^p − q_u u1(k)² (paper eq. 20: p = 2). Episodes
are truncated after `horizon` samples and terminated when the reward (bound_on=step, paper Sec. V
text) or the running return (bound_on=return, paper Algorithm 1) falls below `bound`, or when the
plant diverges.
With env.reference_draws each copy tracks its own reference, drawn per episode
(rlsmc/dynamics/reference_draws.py).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import torch
from tensordict import TensorDict, TensorDictBase
from torch import Tensor
from torchrl.data import Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from rlsmc.dynamics.reference_draws import ReferenceFamily, reference_family_of
from rlsmc.dynamics.uncertainty import draw_parameters
from rlsmc.runtime.errors import ConfigError
from rlsmc.runtime.validate import check_node
from rlsmc.sim.config import EnvConfig
from rlsmc.sim.coupled import CoupledPlants
from rlsmc.sim.observation import observation_layout, observe
from rlsmc.sim.starts import Starts
from rlsmc.sim.transition import EpisodeRules, transition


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
        references: ReferenceFamily | None = None,
        error_power: float = 2.0,
    ) -> None:
        super().__init__(batch_size=torch.Size([batch_size]), device=device)
        n = plants.order
        self.plants, self.horizon, self.bound, self.bound_on = plants, horizon, bound, bound_on
        self.features = tuple(features)
        # d_hat (rlsmc/sim/observation.py) is carried in the tensordict from sample to sample.
        self.estimate = "d_hat" in self.features
        self.rules = EpisodeRules.make(
            q, q_u, horizon, bound, bound_on, divergence_bound, plants.dtype, error_power
        )
        self.starts = Starts(x0, xhat0, x0_box, plants.dtype)
        self.rng = torch.Generator().manual_seed(0)
        # A population's env (rlsmc/training/population.py): K groups of B/K copies, each group
        # drawing its starts, truths and references from its own generator, in the order and at
        # the resets its agent's single run would (set_group_seeds).
        self.group_rngs: list[torch.Generator] | None = None
        # Per-episode randomisation of the truth (uncertainty.randomise): the draws travel in the
        # tensordict ("plant_params" [B, k]), so a saved carrier resumes the same episodes.
        self.ranges = dict(plants.uncertainty.randomise)
        # Per-episode references (env.reference_draws): "reference_params" [B, width] likewise.
        self.references = references
        obs_dim = len(observation_layout(self.features, n))
        B = (batch_size,)
        extra = {}
        if self.ranges:
            extra["plant_params"] = Unbounded(
                shape=(*B, len(self.ranges)), dtype=plants.dtype, device=device
            )
        if self.estimate:
            extra["d_hat"] = Unbounded(shape=(*B, 1), dtype=plants.dtype, device=device)
        if references is not None:
            extra["reference_params"] = Unbounded(
                shape=(*B, references.width), dtype=plants.dtype, device=device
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
    def set_group_seeds(self, seeds: Sequence[int]) -> None:
        """Split the copies into len(seeds) equal groups, group g's draws from a generator seeded
        with seeds[g] (as a single env of B/K copies seeded so would draw)."""
        if self.batch_size[0] % len(seeds):
            raise ValueError(f"{self.batch_size[0]} copies: not {len(seeds)} equal groups")
        self.group_rngs = [torch.Generator().manual_seed(int(s)) for s in seeds]

    def _groups(self, mask: Tensor | None) -> list[tuple[int, torch.Generator]]:
        """(copies, generator) per group: its own generator, or a throwaway one for a group
        none of whose copies resets (`mask`), as its single run would not have reset then."""
        B = self.batch_size[0]
        size = B // len(self.group_rngs)
        out = []
        for g, rng in enumerate(self.group_rngs):
            resets = mask is None or bool(mask.reshape(B)[g * size : (g + 1) * size].any())
            out.append((size, rng if resets else torch.Generator()))
        return out

    def _draw(self, draw, mask: Tensor | None) -> Tensor:
        """draw(count, generator) for every copy: one call on the env's generator, or one per
        group (`_groups`)."""
        if self.group_rngs is None:
            return draw(self.batch_size[0], self.rng)
        return torch.cat([draw(size, rng) for size, rng in self._groups(mask)])

    def _noise(self, mask: Tensor | None = None):
        """The measurement noise's generator: the env's, or per group (`_groups`)."""
        return self.rng if self.group_rngs is None else self._groups(mask)

    def _reset(self, tensordict: TensorDictBase | None, **kwargs) -> TensorDictBase:
        B = self.batch_size[0]
        mask = None if tensordict is None else tensordict.get("_reset", None)
        X = self._draw(self.starts.draw, mask).to(self.device)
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
        extra, d_hat = {}, None
        if self.estimate:  # zero at an episode's start
            d_hat = torch.zeros(B, dtype=self.plants.dtype, device=self.device)
            if mask is not None and tensordict is not None and "d_hat" in tensordict.keys():
                d_hat = torch.where(~mask.reshape(B), tensordict["d_hat"].reshape(B), d_hat)
            extra["d_hat"] = d_hat.unsqueeze(-1)
        if self.ranges:
            dtype = self.plants.dtype

            def truths(count: int, rng: torch.Generator) -> Tensor:
                draws = draw_parameters(self.ranges, count, rng, dtype)
                return torch.stack(list(draws.values()), dim=-1)

            P = self._draw(truths, mask).to(self.device)
            if mask is not None and tensordict is not None and "plant_params" in tensordict.keys():
                P = torch.where(~mask.reshape(B, 1), tensordict["plant_params"], P)
            extra["plant_params"] = P
        reference = None
        if self.references is not None:
            family, dtype = self.references, self.plants.dtype
            R = self._draw(lambda count, rng: family.draw(count, rng, dtype), mask).to(self.device)
            keep = tensordict is not None and "reference_params" in tensordict.keys()
            if mask is not None and keep:
                R = torch.where(~mask.reshape(B, 1), tensordict["reference_params"], R)
            extra["reference_params"] = R
            reference = self.references.reference(R)
        return TensorDict(
            {
                **extra,
                "observation": observe(
                    self.plants, self.features, t, X, self._noise(mask), reference, d_hat
                ),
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
        extra, stacked = {}, None
        if self.ranges:
            P = tensordict["plant_params"]
            extra["plant_params"] = P
            stacked = self.plants.randomised(dict(zip(self.ranges, P.unbind(-1), strict=True)))
        reference = None
        if self.references is not None:
            extra["reference_params"] = tensordict["reference_params"]
            reference = self.references.reference(extra["reference_params"])
        ret = tensordict["episode_return"].squeeze(-1).to(self.plants.dtype)
        steps = tensordict["step_count"].squeeze(-1)
        s = transition(
            self.plants,
            self.rules,
            t,
            X,
            u1,
            ret,
            steps,
            stacked=stacked,
            reference=reference,
            estimate=self.estimate,
        )
        if self.estimate:
            extra["d_hat"] = s.d_hat.unsqueeze(-1)
        return TensorDict(
            {
                **extra,
                "observation": observe(
                    self.plants, self.features, s.t, s.X, self._noise(), reference, s.d_hat
                ),
                "state": s.X,
                "time": s.t.unsqueeze(-1),
                "episode_return": s.ret.unsqueeze(-1).float(),
                "step_count": s.steps.unsqueeze(-1),
                "diverged": s.diverged.unsqueeze(-1),
                "reward": s.reward.unsqueeze(-1).float(),
                "done": (s.terminated | s.truncated).unsqueeze(-1),
                "terminated": s.terminated.unsqueeze(-1),
                "truncated": s.truncated.unsqueeze(-1),
            },
            batch_size=self.batch_size,
            device=self.device,
        )

    def _set_seed(self, seed: int | None) -> None:
        self.rng = torch.Generator().manual_seed(0 if seed is None else int(seed))


def make_env(cfg, plants: CoupledPlants, device: str | torch.device = "cpu") -> CoupledPlantEnv:
    """The batched env from the `env` node (reward, horizon, bound, initial states, features)."""
    check_node(cfg, EnvConfig, "env")
    n = plants.order
    q = [float(v) for v in cfg.q]
    if len(q) != n:
        raise ConfigError(f"env.q={q}: needs {n} weights, one per state")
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
    references = reference_family_of(cfg.get("reference_draws"), plants.smc.reference)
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
        references=references,
        error_power=float(cfg.error_power),
    )
