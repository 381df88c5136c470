"""Forced Duffing oscillator: x2' = −delta·x2 − alpha·x1 − beta·x1³ + forcing·cos(omega·t) + gain·u.

With alpha < 0 < beta it is the double-well oscillator; the periodic forcing makes f explicitly
time-varying. The simplified model (conf/plant/duffing.yaml) drops the cubic spring and the
forcing, so Δf carries both.
"""

from __future__ import annotations

import dataclasses

import torch
from torch import Tensor

from rlsmc.dynamics.plants.base import NormalFormPlant


@dataclasses.dataclass
class Duffing(NormalFormPlant):
    delta: float | Tensor = 0.0
    alpha: float | Tensor = 1.0
    beta: float | Tensor = 0.0
    forcing: float | Tensor = 0.0
    omega: float | Tensor = 1.0
    gain: float | Tensor = 1.0

    order = 2
    positive = ("gain",)

    def f(self, t: Tensor, x: Tensor) -> Tensor:
        x1, x2 = x[..., 0], x[..., 1]
        drive = self.forcing * torch.cos(self.omega * t)
        return -self.delta * x2 - self.alpha * x1 - self.beta * x1**3 + drive

    def g(self, t: Tensor, x: Tensor) -> Tensor:
        return self.gain * x[..., 0].new_ones(())
