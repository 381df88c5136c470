"""Control laws on the original plant, one interface and a registry (docs/baselines.md).

A law maps (t, x, x̂, û(t, x), û(t, x̂), u1, z) to (u, u1, ż): the original plant's input, the
correction it amounts to (u − û(t, x), or the given u1 for the nominal law) and the rate of the
law's own state z (None for memoryless laws). The coupled plants evaluate it at the start of
every substep and hold u and ż over it, so z advances by h·ż per substep and must be carried
across substeps and samples like the plant state. Per copy (evaluation suites), `reference`
replaces the designed reference of the laws built on û, and `true` the oracle's truth.

- nominal: û(t, x) + u1 — the paper's law, u1 from a policy (zero alone).
- oracle: the error-system SMC designed with the TRUE plant (rlsmc/control/oracle.py); ignores u1.
- boundary_layer: the nominal law on the original plant with sign(σ̂) replaced by sat(σ̂/φ)
  and μ̂ by the gain k; ignores u1.
- super_twisting: û_eq − (k1|σ̂|^½ sign σ̂ + v)/(a_n ĝ), v' = k2 sign σ̂ (state z = v); ignores u1.
"""

from __future__ import annotations

import dataclasses
from typing import ClassVar, Protocol

import torch
from torch import Tensor

from rlsmc.control.nominal import NominalSMC
from rlsmc.control.oracle import OracleSMC
from rlsmc.dynamics.plants.base import NormalFormPlant
from rlsmc.dynamics.reference import Reference

LawOutput = tuple[Tensor, Tensor, Tensor | None]  # (u, u1, ż)


class ControlLaw(Protocol):
    name: ClassVar[str]
    state_dim: ClassVar[int]  # size of z; 0: memoryless

    def initial_state(self, batch: int, dtype: torch.dtype) -> Tensor | None: ...

    def __call__(
        self,
        t: Tensor,
        x: Tensor,
        x_hat: Tensor,
        u_hat: Tensor,
        u_hat_model: Tensor,
        u1: Tensor,
        z: Tensor | None,
        reference: Reference | None = None,
        true: NormalFormPlant | None = None,
    ) -> LawOutput: ...


class _Memoryless:
    state_dim: ClassVar[int] = 0

    def initial_state(self, batch: int, dtype: torch.dtype) -> Tensor | None:
        return None


@dataclasses.dataclass
class NominalLaw(_Memoryless):
    name: ClassVar[str] = "nominal"

    def __call__(
        self, t, x, x_hat, u_hat, u_hat_model, u1, z, reference=None, true=None
    ) -> LawOutput:
        return u_hat + u1, u1, None


@dataclasses.dataclass
class OracleLaw(_Memoryless):
    model: NormalFormPlant
    oracle: OracleSMC
    name: ClassVar[str] = "oracle"

    def __call__(
        self, t, x, x_hat, u_hat, u_hat_model, u1, z, reference=None, true=None
    ) -> LawOutput:
        xh_n_dot = self.model.f(t, x_hat) + self.model.g(t, x_hat) * u_hat_model
        u = self.oracle.control(t, x, x - x_hat, xh_n_dot, true)
        return u, u - u_hat, None


@dataclasses.dataclass
class BoundaryLayerLaw(_Memoryless):
    smc: NominalSMC
    gain: float  # k
    phi: float  # boundary-layer width φ
    name: ClassVar[str] = "boundary_layer"

    def __call__(
        self, t, x, x_hat, u_hat, u_hat_model, u1, z, reference=None, true=None
    ) -> LawOutput:
        drift, s, a_n_g = self.smc.parts(t, x, reference)
        u = -(drift + self.gain * torch.clamp(s / self.phi, -1.0, 1.0)) / a_n_g
        return u, u - u_hat, None


@dataclasses.dataclass
class SuperTwistingLaw:
    smc: NominalSMC
    k1: float
    k2: float
    name: ClassVar[str] = "super_twisting"
    state_dim: ClassVar[int] = 1  # z = v, the integral term; v(0) = 0

    def initial_state(self, batch: int, dtype: torch.dtype) -> Tensor:
        return torch.zeros(batch, 1, dtype=dtype)

    def __call__(
        self, t, x, x_hat, u_hat, u_hat_model, u1, z, reference=None, true=None
    ) -> LawOutput:
        if z is None:
            raise ValueError("law=super_twisting carries its integrator v: pass its state z")
        drift, s, a_n_g = self.smc.parts(t, x, reference)
        sign = torch.sign(s)
        u = -(drift + self.k1 * s.abs().sqrt() * sign + z[..., 0]) / a_n_g
        return u, u - u_hat, (self.k2 * sign).unsqueeze(-1)


LAWS: dict[str, type] = {
    law.name: law for law in (NominalLaw, OracleLaw, BoundaryLayerLaw, SuperTwistingLaw)
}


def resolve_law(
    law: str | ControlLaw, model: NormalFormPlant, oracle: OracleSMC | None
) -> ControlLaw:
    """A law object from a name that needs no parameters of its own ('nominal', 'oracle')."""
    if not isinstance(law, str):
        return law
    if law == "nominal":
        return NominalLaw()
    if law == "oracle":
        if oracle is None:
            raise ValueError("law=oracle needs an OracleSMC")
        return OracleLaw(model, oracle)
    raise ValueError(f"law={law!r}: pass a law object (rlsmc.control.make_law) for {sorted(LAWS)}")
