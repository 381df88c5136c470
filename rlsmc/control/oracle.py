"""Oracle: an SMC on the error system designed with the TRUE plant (perfect knowledge).

With σ = Σ a_i e_i, e = x − x̂, and x̂_n' = f(x̂) + g(x̂) û(t, x̂) the simplified closed loop,
σ' = Σ_{i<n} a_i e_{i+1} + a_n [F(x) + G(x) u − x̂_n'] with F, G the true f + Δf, g + Δg.
Choosing

    u = [x̂_n' − F(x) − (Σ_{i<n} a_i e_{i+1} + η sign σ)/a_n] / G(x)

gives σ' = −η sign σ: σ reaches 0 within |σ(0)|/η, after which e decays on the surface.
It is the upper bound for any learned u1 = u − û(t, x); it is not realisable without the truth.
"""

from __future__ import annotations

import dataclasses

import torch
from torch import Tensor

from rlsmc.control.surface import sigma
from rlsmc.dynamics.plants.base import NormalFormPlant


@dataclasses.dataclass
class OracleSMC:
    true: NormalFormPlant
    a: Tensor
    eta: float

    def control(
        self,
        t: Tensor,
        x: Tensor,
        e: Tensor,
        xhat_n_dot: Tensor,
        true: NormalFormPlant | None = None,
    ) -> Tensor:
        """u for the error e = x − x̂; `true` replaces the designed truth (per copy: parameters
        [B], each case's own plant)."""
        plant = self.true if true is None else true
        a = self.a.to(x.dtype)
        a_n = a[-1]
        couple = (a[:-1] * e[..., 1:]).sum(-1) + self.eta * torch.sign(sigma(a, e))
        return (xhat_n_dot - plant.f(t, x) - couple / a_n) / plant.g(t, x)
