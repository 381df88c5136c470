"""Robustness of a controller: RMS e1 over a grid of initial conditions (one batched rollout)
and RMS e1 against the plant-model mismatch scale."""

from __future__ import annotations

import copy
from collections.abc import Mapping, Sequence

import numpy as np
import torch
from omegaconf import DictConfig, open_dict

from rlsmc.config.schema import GridConfig
from rlsmc.evaluation.metrics import rms
from rlsmc.evaluation.rollout import Policy, rollout_batch
from rlsmc.runtime.errors import ConfigError
from rlsmc.runtime.validate import check_node
from rlsmc.sim.coupled import CoupledPlants
from rlsmc.sim.physics import make_loop, make_physics


def grid_axes(cfg) -> tuple[np.ndarray, np.ndarray]:
    """The x1 and x2 values of the `figures.grid` node."""
    check_node(cfg, GridConfig, "figures.grid")
    return tuple(np.linspace(*map(float, cfg[key]), cfg.points) for key in ("x1", "x2"))


def rms_e1_grid(
    plants: CoupledPlants,
    policy: Policy,
    x1: Sequence[float],
    x2: Sequence[float],
    xhat0: Sequence[float] | None,
    horizon: int,
    env_cfg,
) -> np.ndarray:
    """RMS e1 [len(x2), len(x1)] from x0 = (x1_i, x2_j, 0, …), all starts as ONE rollout of
    B = len(x1)·len(x2) copies; x̂0 = x0 unless given. A diverged start gives NaN."""
    if plants.order < 2:
        raise ConfigError(f"figures.grid: needs a plant of order >= 2 (order {plants.order})")
    X1, X2 = np.meshgrid(np.asarray(x1, float), np.asarray(x2, float))
    x0 = torch.zeros(X1.size, plants.order, dtype=plants.dtype)
    x0[:, 0] = torch.as_tensor(X1.reshape(-1), dtype=plants.dtype)
    x0[:, 1] = torch.as_tensor(X2.reshape(-1), dtype=plants.dtype)
    with np.errstate(invalid="ignore", over="ignore"):
        traj = rollout_batch(plants, policy, x0, xhat0, horizon, env_cfg)
        values = rms(traj["e"][:, 1:, 0].numpy(), axis=1)
    return values.reshape(X1.shape)


def rms_e1_vs_mismatch(
    cfg: DictConfig,
    law: str,
    policy: Policy,
    scales: Sequence[float],
    starts: Mapping[str, Sequence[float]],
) -> dict[str, list[float]]:
    """RMS e1 per named start with the truth moved to model + s·(truth − model) for each s in
    `scales`; the controller stays as designed. Under the nominal law (the policies' law, which
    is designed on the model alone) every (scale, start) is one copy of ONE rollout with its own
    truth (CoupledPlants.with_truths); a law designed with the truth (a baseline) is rebuilt
    and rolled out per scale."""
    out: dict[str, list[float]] = {name: [] for name in starts}
    x0 = [list(map(float, v)) for v in starts.values()]
    truths = [make_physics(_scaled(cfg, s)).true for s in scales]  # each s >= 0: FiguresConfig
    horizon = int(cfg.eval.horizon)
    if law == "nominal":
        plants = make_loop(cfg, make_physics(cfg), law=law)
        x = torch.tensor([v for _ in scales for v in x0], dtype=plants.dtype)
        stacked = plants.with_truths([t for t in truths for _ in x0])
        with np.errstate(invalid="ignore", over="ignore"):
            traj = rollout_batch(plants, policy, x, cfg.eval.xhat0, horizon, cfg.env, stacked)
            values = rms(traj["e"][:, 1:, 0].numpy(), axis=1).reshape(len(scales), len(x0))
        for row in values:
            for name, v in zip(starts, row, strict=True):
                out[name].append(float(v))
        return out
    for s in scales:
        scaled = _scaled(cfg, s)
        plants = make_loop(scaled, make_physics(scaled), law=law)
        x = torch.tensor(x0, dtype=plants.dtype)
        with np.errstate(invalid="ignore", over="ignore"):
            traj = rollout_batch(plants, policy, x, cfg.eval.xhat0, horizon, cfg.env)
            values = rms(traj["e"][:, 1:, 0].numpy(), axis=1)
        for name, v in zip(starts, values, strict=True):
            out[name].append(float(v))
    return out


def _scaled(cfg: DictConfig, s: float) -> DictConfig:
    scaled = copy.deepcopy(cfg)
    with open_dict(scaled):
        scaled.plant.mismatch = float(s)
    return scaled
