"""What a correction held over each sample can achieve, computed with the TRUE plant: the floor
under any learned u1 (u1 is held over the sample while û and Δf(x) move; docs/training.md).

For each start (x̂0 = x0, the run's reference and truth), RMS e1 over the horizon of:
- `nominal`: u1 = 0;
- `held_cancellation`: u1 = u1*(x_k) = (ĝ/g − 1)·û(t_k, x_k) + (f̂ − f)(x_k)/g(x_k), the exact
  continuous cancellation evaluated at the sample and held;
- `gain_per_substep`: u = (ĝ/g)·û(t, x) recomputed every substep plus the held (f̂ − f)(x_k)/g:
  only the term in x held (the affine head's structure with its gain applied continuously);
- `one_step_deadbeat`: the held u1 that brings σ(e) = Σ a_i e_i closest to 0 at the next sample,
  searched on the simulator itself (the best one sample ahead, greedy: not a bound over the
  horizon).
All run the same simulation contract as training (rlsmc/sim/coupled.py)."""

from __future__ import annotations

import math
from pathlib import Path

import torch
from omegaconf import DictConfig

from rlsmc.runtime.io import write_json
from rlsmc.sim.coupled import ORIGINAL, CoupledPlants
from rlsmc.sim.physics import Physics, make_loop, make_physics

CORRECTIONS = ("nominal", "held_cancellation", "gain_per_substep", "one_step_deadbeat")


class _GainPerSubstep:
    """u = (ĝ/g)·û(t, x) + u1 on the original plant, recomputed every substep."""

    name, state_dim = "gain_per_substep", 0

    def __init__(self, physics: Physics) -> None:
        self.physics = physics

    def initial_state(self, batch: int, dtype: torch.dtype) -> None:
        return None

    def __call__(self, t, x, x_hat, u_hat, u_hat_model, u1, z, **per_copy):
        tt = t.unsqueeze(-1)
        ratio = self.physics.model.g(tt, x) / self.physics.true.g(tt, x)
        u = ratio * u_hat + u1
        return u, u - u_hat, None


def _held_parts(physics: Physics, t: torch.Tensor, x: torch.Tensor) -> tuple:
    """((ĝ/g − 1)·û, (f̂ − f)/g) at the sample (t [1], x [1, n])."""
    tt = t.unsqueeze(-1)
    true, model = physics.true, physics.model
    g = true.g(tt, x)
    gain = (model.g(tt, x) / g - 1) * physics.smc.control(tt, x)
    return gain, (model.f(tt, x) - true.f(tt, x)) / g


def _deadbeat(loop: CoupledPlants, physics: Physics, t, X, guess: float, span: float = 8.0):
    """The held u1 minimising |σ(e)| at the next sample, and that sample: a batched search over
    guess ± span in 400 steps, then ± one step around the best in 400 more (σ(e_k+1) is not
    smooth in u1: û's sign(σ̂) switches inside the sample, so no root finder is used)."""
    a = physics.smc.a.to(X.dtype)
    centre, half = guess, span
    for _ in range(2):
        u = centre + torch.linspace(-half, half, 401, dtype=X.dtype)
        Xs = X.expand(u.shape[0], -1, -1)
        _, X_next, _ = loop.advance(t.expand(u.shape[0]), Xs, u)
        sigma = ((X_next[:, 0] - X_next[:, 1]) * a).sum(-1).abs()
        best = int(sigma.argmin())
        centre, half = float(u[best]), 2 * half / 400
    return X_next[best : best + 1]


def held_floor_case(cfg: DictConfig, x0: list[float], correction: str) -> float:
    """RMS e1 over env.horizon samples from x0 (x̂0 = x0) under `correction`."""
    physics = make_physics(cfg)
    loop = make_loop(cfg, physics, compile=False)
    if correction == "gain_per_substep":
        loop.control_law = _GainPerSubstep(physics)
    X = torch.tensor([[x0, x0]], dtype=loop.dtype)
    t = torch.zeros(1, dtype=loop.dtype)
    squares = []
    for _ in range(int(cfg.env.horizon)):
        x = X[:, ORIGINAL, :]
        gain, residual = _held_parts(physics, t, x)
        if correction == "one_step_deadbeat":
            X = _deadbeat(loop, physics, t, X, float((gain + residual).reshape(())))
            t = t + loop.ts
        else:
            u1 = {
                "nominal": torch.zeros_like(gain),
                "held_cancellation": gain + residual,
                "gain_per_substep": residual,
            }[correction]
            t, X, _ = loop.advance(t, X, u1.reshape(1))
        squares.append(float(X[0, 0, 0] - X[0, 1, 0]) ** 2)
    return math.sqrt(sum(squares) / len(squares))


def held_floor(cfg: DictConfig, starts: list[list[float]]) -> list[dict]:
    """One row per start: {"x0", <correction>: RMS e1, ...} for every correction."""
    return [
        {"x0": list(x0), **{c: held_floor_case(cfg, list(x0), c) for c in CORRECTIONS}}
        for x0 in starts
    ]


STARTS = [[0.0, 0.0], [2.0, -1.0], [-2.0, 2.0], [2.0, 2.0], [2.0, -2.0], [-2.0, -2.0]]


def held_floor_report(cfg: DictConfig) -> list[dict]:
    """held_floor over STARTS into <run dir>/held_floor.json, and a table on stdout."""
    rows = held_floor(cfg, STARTS)
    write_json(Path(cfg.paths.output_dir) / "held_floor.json", rows)
    print("x0 | " + " | ".join(CORRECTIONS))
    for row in rows:
        print(f"{row['x0']} | " + " | ".join(f"{row[c]:.4f}" for c in CORRECTIONS))
    return rows
