"""Nominal SMC designed on the simplified model (paper eq. 6-7 with Remark 2).

With ê = x − (y, y', …, y^(n-1)) and σ̂ = Σ a_i ê_i, the law û = û_eq + û_c makes
σ̂' = −μ̂·sign(σ̂) on the model:

    û_eq = −[Σ_{i<n} a_i ê_{i+1} + a_n (f(t, x) − y^(n))] / (a_n g(t, x))
    û_c  = −μ̂ sign(σ̂) / (a_n g(t, x))

so σ̂ reaches 0 within |σ̂(0)|/μ̂ and stays there. The paper's printed n = 2 special case
(Section V) carries `+x̂_2` where the general formula gives `−x̂_2` (docs/physics.md).
"""

from __future__ import annotations

import dataclasses

import torch
from torch import Tensor

from rlsmc.control.surface import sigma
from rlsmc.dynamics.plants.base import NormalFormPlant
from rlsmc.dynamics.reference import Reference


@dataclasses.dataclass
class NominalSMC:
    model: NormalFormPlant
    reference: Reference
    a: Tensor  # surface coefficients, shape [n]
    mu: float  # μ̂ > 0, the reaching rate of σ̂

    @property
    def order(self) -> int:
        return self.a.shape[-1]

    def tracking_error(
        self, t: Tensor, x: Tensor, reference: Reference | None = None
    ) -> tuple[Tensor, Tensor]:
        """ê = x − (y … y^(n-1)) and y^(n); t broadcasts against x[..., 0]. `reference` replaces
        the designed one (per copy: rlsmc.dynamics.reference.batch_references)."""
        ref = self.reference if reference is None else reference
        y = ref.derivatives(t, self.order)
        return x - y[..., :-1], y[..., -1]

    def sigma(self, t: Tensor, x: Tensor, reference: Reference | None = None) -> Tensor:
        return sigma(self.a, self.tracking_error(t, x, reference)[0])

    def parts(
        self, t: Tensor, x: Tensor, reference: Reference | None = None
    ) -> tuple[Tensor, Tensor, Tensor]:
        """(drift, σ̂, a_n g) on the model: û_eq = −drift / (a_n g), shared by the baselines."""
        e_hat, y_n = self.tracking_error(t, x, reference)
        a = self.a.to(x.dtype)
        a_n = a[-1]
        f, g = self.model.f_and_g(t, x)
        drift = (a[:-1] * e_hat[..., 1:]).sum(-1) + a_n * (f - y_n)
        return drift, sigma(a, e_hat), a_n * g

    def control(self, t: Tensor, x: Tensor, reference: Reference | None = None) -> Tensor:
        """û(t, x) for states x of shape [..., n] (either plant)."""
        drift, s, gain = self.parts(t, x, reference)
        return -(drift + self.mu * torch.sign(s)) / gain
