"""A generic n-th order normal-form plant with polynomial drift and constant gain.

x_n' = −Σ_i c_i·x_i − Σ_i d_i·x_i³ + gain·u,  with c, d of length n.
Used for third-order (and higher) plants; n is the length of `c`.
"""

from __future__ import annotations

import dataclasses

import torch
from torch import Tensor

from rlsmc.dynamics.plants.base import NormalFormPlant


@dataclasses.dataclass
class PolynomialChain(NormalFormPlant):
    c: tuple[float, ...] | Tensor
    d: tuple[float, ...] | Tensor | None = None
    gain: float | Tensor = 1.0

    order = 0  # set per instance from len(c)

    def __post_init__(self) -> None:
        self.order = len(self.c) if not isinstance(self.c, Tensor) else self.c.shape[-1]
        if self.d is None:
            self.d = tuple(0.0 for _ in range(self.order))

    def validate(self, where: str) -> None:
        if not bool((torch.as_tensor(self.gain) != 0).all()):
            raise ValueError(f"{where}.gain={self.gain}: must be non-zero")
        if len(self.d) != self.order:
            raise ValueError(
                f"{where}.d={list(self.d)}: must have the same length as c ({self.order})"
            )
        super().validate(where)

    def f(self, t: Tensor, x: Tensor) -> Tensor:
        c = torch.as_tensor(self.c, dtype=x.dtype)
        d = torch.as_tensor(self.d, dtype=x.dtype)
        return -(c * x).sum(-1) - (d * x**3).sum(-1)

    def g(self, t: Tensor, x: Tensor) -> Tensor:
        return self.gain * x[..., 0].new_ones(())
