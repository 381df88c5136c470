"""Mass-spring-damper with linear and quadratic damping and a cubic spring (paper eq. 23-24).

x2' = (−c_lin·x2 − c_quad·x2|x2| − k·x1 − b·x1³ + u) / m

The paper's original plant is (m, c_lin, c_quad, k, b) = (0.8, 0, 2.2, 5.5, 1.5), its linear
simplified model (1, 2, 0, 5, 0). One parameter family holds both, so a mismatch scale can move
the truth continuously towards the model.
"""

from __future__ import annotations

import dataclasses

from torch import Tensor

from rlsmc.dynamics.plants.base import NormalFormPlant


@dataclasses.dataclass
class MassSpringDamper(NormalFormPlant):
    m: float | Tensor
    c_lin: float | Tensor = 0.0
    c_quad: float | Tensor = 0.0
    k: float | Tensor = 0.0
    b: float | Tensor = 0.0

    order = 2
    positive = ("m",)

    def f(self, t: Tensor, x: Tensor) -> Tensor:
        x1, x2 = x[..., 0], x[..., 1]
        return (
            -self.c_lin * x2 - self.c_quad * x2 * x2.abs() - self.k * x1 - self.b * x1**3
        ) / self.m

    def g(self, t: Tensor, x: Tensor) -> Tensor:
        return (1.0 / self.m) * x[..., 0].new_ones(())
