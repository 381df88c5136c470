"""The `env` node (conf/env/default.yaml), each key declared once with its type and rule
(rlsmc/runtime/keys.py): the simulation contract read by make_coupled (rlsmc/sim/coupled.py),
the reward and episode limits of the transition (rlsmc/sim/transition.py) and the training env
(rlsmc/training/env.py make_env). Lengths against the plant's order are checked there."""

from __future__ import annotations

from typing import Any

from rlsmc.dynamics.integrate import INTEGRATORS
from rlsmc.runtime.keys import each, ge, gt, key, le, node, nonempty, one_of
from rlsmc.sim.coupled import DTYPES
from rlsmc.sim.observation import FEATURES
from rlsmc.sim.transition import BOUND_ON

TRAIN = "train"  # keys only training reads (a command-line override for evaluate.py is warned)


@node
class EnvConfig:
    ts: float = key(gt(0))
    substeps: int = key(ge(1))
    integrator: str = key(one_of(INTEGRATORS))
    dtype: str = key(one_of(DTYPES))
    batch_size: int = key(ge(1), only=TRAIN)
    horizon: int = key(ge(1))
    q: list[float] = key(each(ge(0)))
    q_u: float = key(ge(0))
    error_power: float = key(gt(0), le(2))
    bound: float | None = key(only=TRAIN)
    bound_on: str = key(one_of(BOUND_ON), only=TRAIN)
    x0: list[float]
    xhat0: list[float] | None = key(only=TRAIN)
    x0_low: list[float] | None = key(only=TRAIN)
    x0_high: list[float] | None = key(only=TRAIN)
    features: list[str] = key(each(one_of(FEATURES)), nonempty())
    divergence_bound: float = key(gt(0))
    compile: bool
    # references drawn per episode and copy (rlsmc/dynamics/reference_draws.py checks the node)
    reference_draws: Any = key(only=TRAIN, default=None)
