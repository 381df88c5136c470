"""A second-order strict-feedback plant simulated in the normal coordinates of Remark 1.

    ξ1' = p·sin ξ1 + (1 + q ξ1²)·ξ2,    ξ2' = −k ξ1 − c ξ2 + b·u

Its state is z = T(ξ) = (ξ1, ξ1'), with f and g of z2' = f + g·u from the Lie-derivative
chain (rlsmc/dynamics/plants/transform.py); by hand (tests/test_strict_feedback.py):

    ξ2 = (z2 − p sin z1)/(1 + q z1²)
    f  = (p cos z1 + 2 q z1 ξ2)·z2 + (1 + q z1²)(−k z1 − c ξ2),   g = b (1 + q z1²).
"""

from __future__ import annotations

import dataclasses

import torch
from torch import Tensor

from rlsmc.dynamics.plants.base import NormalFormPlant
from rlsmc.dynamics.plants.transform import normal_form, to_normal, to_strict


@dataclasses.dataclass
class StrictFeedback(NormalFormPlant):
    p: float | Tensor = 0.0
    q: float | Tensor = 0.0
    k: float | Tensor = 1.0
    c: float | Tensor = 1.0
    b: float | Tensor = 1.0

    order = 2
    positive = ("b",)

    def validate(self, where: str) -> None:
        super().validate(where)
        if not bool((torch.as_tensor(self.q) >= 0).all()):  # g1 = 1 + q ξ1² never vanishes
            raise ValueError(f"{where}.q={self.q}: must be >= 0")

    # ξ_i' = f_i + g_i ξ_{i+1}, ξ_n' = f_n + g_n u
    @property
    def strict_fields(self):
        fs = (
            lambda t, xi: self.p * torch.sin(xi[..., 0]),
            lambda t, xi: -self.k * xi[..., 0] - self.c * xi[..., 1],
        )
        gs = (
            lambda t, xi: 1.0 + self.q * xi[..., 0] ** 2,
            lambda t, xi: self.b * xi.new_ones(()),
        )
        return fs, gs

    def f(self, t: Tensor, x: Tensor) -> Tensor:
        return normal_form(t, x, *self.strict_fields)[0]

    def g(self, t: Tensor, x: Tensor) -> Tensor:
        return normal_form(t, x, *self.strict_fields)[1]

    def f_and_g(self, t: Tensor, x: Tensor) -> tuple[Tensor, Tensor]:
        return normal_form(t, x, *self.strict_fields)  # one chain for both

    def dynamics(self, t: Tensor, x: Tensor, u: Tensor) -> Tensor:
        f, g = self.f_and_g(t, x)
        return torch.cat([x[..., 1:], (f + g * u).unsqueeze(-1)], dim=-1)

    def to_normal(self, t, xi: Tensor) -> Tensor:
        return to_normal(t, xi, *self.strict_fields)

    def to_strict(self, t, z: Tensor) -> Tensor:
        return to_strict(t, z, *self.strict_fields)
