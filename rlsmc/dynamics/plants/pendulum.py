"""Inverted pendulum about its upright position, angle x1 from the vertical.

m l² θ'' = m g l sin θ − b θ' + u, i.e. in normal form
x2' = (grav/l)·sin x1 − (b/(m l²))·x2 + u/(m l²).

The sin nonlinearity is part of both the truth and the model; the model's mass and length differ
from the truth's (conf/plant/inverted_pendulum.yaml).
"""

from __future__ import annotations

import dataclasses

import torch
from torch import Tensor

from rlsmc.dynamics.plants.base import NormalFormPlant


@dataclasses.dataclass
class InvertedPendulum(NormalFormPlant):
    m: float | Tensor
    l: float | Tensor  # noqa: E741 (the pendulum's length)
    b: float | Tensor = 0.0  # viscous friction at the pivot
    grav: float | Tensor = 9.81

    order = 2
    positive = ("m", "l")

    def f(self, t: Tensor, x: Tensor) -> Tensor:
        x1, x2 = x[..., 0], x[..., 1]
        return (self.grav / self.l) * torch.sin(x1) - self.b / (self.m * self.l**2) * x2

    def g(self, t: Tensor, x: Tensor) -> Tensor:
        return (1.0 / (self.m * self.l**2)) * x[..., 0].new_ones(())
