"""The coupled plants: the original plant under u = û(t, x) + u1 and the simplified closed loop.

Both plants are simulated as one stacked state X of shape [B, 2, n]: row 0 is the original
plant x, row 1 the simplified model x̂. Simulation contract (docs/physics.md):
- one sample lasts ts; it is integrated in `substeps` fixed steps of the chosen integrator;
- the model-based laws (û on both rows, and the law on row 0: rlsmc/control/laws.py) are
  recomputed at the start of every substep and held over it;
- the learned term u1 is held over the whole sample;
- a law with its own state z (super-twisting's integrator) advances it by h·ż per substep;
  z is part of the simulation state: `advance` takes and returns it.

Per copy (evaluation suites, rlsmc/evaluation/suite_eval.py), `advance` and `controls` take the
stacked (truth, model) pair with truth parameters [B] (`plants`, e.g. `randomised` or
`with_truths`) and a reference with fields [B] (`reference`); without them the configured ones
are used, exactly as before. The oracle law then uses each copy's own truth.
"""

from __future__ import annotations

import dataclasses

import torch
from torch import Tensor

from rlsmc.control.laws import ControlLaw, resolve_law
from rlsmc.control.nominal import NominalSMC
from rlsmc.control.oracle import OracleSMC
from rlsmc.control.surface import sigma
from rlsmc.dynamics.integrate import INTEGRATORS
from rlsmc.dynamics.plants.base import NormalFormPlant, stack
from rlsmc.dynamics.reference import Reference
from rlsmc.dynamics.uncertainty import NONE, Uncertainty

ORIGINAL, SIMPLIFIED = 0, 1


@dataclasses.dataclass
class Controls:
    """What is applied over one substep, each of shape [B]."""

    u_hat: Tensor  # û(t, x): the nominal law evaluated on the original plant
    u1: Tensor  # the correction actually applied (u − û(t, x))
    u: Tensor  # the original plant's input
    u_hat_model: Tensor  # û(t, x̂): the simplified plant's input
    z_rate: Tensor | None = None  # ż of the law's own state, held over the substep


class CoupledPlants:
    def __init__(
        self,
        true: NormalFormPlant,
        model: NormalFormPlant,
        smc: NominalSMC,
        ts: float,
        substeps: int,
        integrator: str = "rk4",
        law: str | ControlLaw = "nominal",
        oracle: OracleSMC | None = None,
        dtype: torch.dtype = torch.float64,
        compile: bool = False,
        uncertainty: Uncertainty = NONE,
    ) -> None:
        self.uncertainty = uncertainty
        self.control_law = resolve_law(law, model, oracle)
        self.law = self.control_law.name
        self.oracle = oracle if oracle is not None else getattr(self.control_law, "oracle", None)
        self.true, self.model, self.smc = true, model, smc
        self.ts, self.substeps, self.integrator = ts, substeps, integrator
        self.h = ts / substeps
        self.order = smc.order
        self.dtype = dtype
        self._step = INTEGRATORS[integrator]
        self._plants = stack(true, model, dtype=dtype)
        # Opt-in: one sample (all substeps, laws and integrator) as one torch.compile'd graph,
        # compiled per batch size on first use (docs/bench: cost, speed, trajectories).
        # cpp_wrapper: the graph's kernels are launched from C++, not Python (B = 1: 1.4x).
        self._advance = (
            torch.compile(self._advance_eager, dynamic=False, options={"cpp_wrapper": True})
            if compile
            else None
        )

    def initial_law_state(self, batch: int) -> Tensor | None:
        """z at t = 0 for `batch` copies: None for a memoryless law."""
        return self.control_law.initial_state(batch, self.dtype)

    def controls(
        self,
        t: Tensor,
        X: Tensor,
        u1: Tensor,
        z: Tensor | None = None,
        plants: NormalFormPlant | None = None,
        reference: Reference | None = None,
    ) -> Controls:
        """Controls at time t (shape [B]) for the stacked state X, given the held u1 (and the
        law's state z); `plants` and `reference` per copy as in `advance`."""
        tt = t.unsqueeze(-1)
        u_both = self.smc.control(tt, X, reference)
        u_hat, u_hat_model = u_both[..., ORIGINAL], u_both[..., SIMPLIFIED]
        per_copy = {}  # only when given: a law of the older signature still runs without them
        if reference is not None:
            per_copy["reference"] = reference
        if plants is not None and self.law == "oracle":
            per_copy["true"] = self.truth_of(plants)
        u, u1, z_rate = self.control_law(
            t, X[..., ORIGINAL, :], X[..., SIMPLIFIED, :], u_hat, u_hat_model, u1, z, **per_copy
        )
        return Controls(u_hat=u_hat, u1=u1, u=u, u_hat_model=u_hat_model, z_rate=z_rate)

    def advance(
        self,
        t: Tensor,
        X: Tensor,
        u1: Tensor,
        z: Tensor | None = None,
        plants: NormalFormPlant | None = None,
        reference: Reference | None = None,
    ) -> tuple[Tensor, Tensor, Tensor | None]:
        """One sample: (t, X, z) -> (t + ts, X', z'), u1 of shape [B] held throughout.

        `plants` replaces the stacked (truth, model) pair, e.g. with per-copy randomised truth
        parameters of shape [B, 2] (rlsmc/training/env.py); the laws keep the configured model,
        the oracle law takes the copies' truths. `reference` replaces the reference of û on
        both plants (and of the laws built on it): per copy, fields [B] (compiled too: one graph
        per reference class mix and batch size, not per drawn object).
        The original plant receives sat(u) + d(t), held over the substep like u, and its x_n'
        gains Δf + δg·G·(sat(u) + d) (rlsmc/dynamics/uncertainty.py)."""
        if self._advance is not None:
            return self._advance(t, X, u1, z, plants, reference)
        return self._advance_eager(t, X, u1, z, plants, reference)

    def _advance_eager(
        self,
        t: Tensor,
        X: Tensor,
        u1: Tensor,
        z: Tensor | None = None,
        plants: NormalFormPlant | None = None,
        reference: Reference | None = None,
    ) -> tuple[Tensor, Tensor, Tensor | None]:
        stacked = self._plants if plants is None else plants
        unc = self.uncertainty
        for j in range(self.substeps):
            tj = t + j * self.h
            c = self.controls(tj, X, u1, z, plants, reference)
            U = torch.stack([unc.actuate(tj, c.u), c.u_hat_model], dim=-1)

            def rhs(tau: Tensor, Z: Tensor, U: Tensor = U) -> Tensor:
                tt = tau.unsqueeze(-1)
                dZ = stacked.dynamics(tt, Z, U)
                if not unc.acts_on_dynamics:
                    return dZ
                g_u = stacked.g(tt, Z)[..., ORIGINAL] * U[..., ORIGINAL]
                extra = unc.extra(tau, Z[..., ORIGINAL, :], g_u)
                pad = torch.zeros_like(dZ)
                pad[..., ORIGINAL, -1] = extra
                return dZ + pad

            X = self._step(rhs, tj, X, self.h)
            if c.z_rate is not None:
                z = z + self.h * c.z_rate  # exact: ż is held over the substep
        return t + self.ts, X, z

    def preview(self, t: Tensor, X: Tensor, reference: Reference | None = None) -> Tensor:
        """x̂ at t + ts, shape [B, n]: the simplified closed loop advanced one sample on its own
        (its input û(t, x̂) reads neither the original plant nor u1: the row `advance` gives)."""
        return self.predict(t, X[..., SIMPLIFIED, :], None, reference)

    def predict(
        self, t: Tensor, x: Tensor, u1: Tensor | None, reference: Reference | None = None
    ) -> Tensor:
        """The model's x at t + ts, shape [B, n], from x [B, n] under the nominal law, û(t, x)
        recomputed every substep on the model's own path, + u1 held (None: û alone, `preview`).
        From the original plant's x it is the sample `advance` simulates, with the model in
        place of the truth and no uncertainty models: what the design knows."""
        for j in range(self.substeps):
            tj = t + j * self.h
            u = self.smc.control(tj, x, reference)
            if u1 is not None:
                u = u + u1

            def rhs(tau: Tensor, Z: Tensor, u: Tensor = u) -> Tensor:
                return self.model.dynamics(tau, Z, u)

            x = self._step(rhs, tj, x, self.h)
        return x

    def step(
        self, t: Tensor, X: Tensor, u1: Tensor, plants: NormalFormPlant | None = None
    ) -> tuple[Tensor, Tensor]:
        """Advance one sample of a memoryless law: (t, X) -> (t + ts, X')."""
        if self.control_law.state_dim:
            raise ValueError(f"law={self.law} carries a state z: use advance(t, X, u1, z)")
        t, X, _ = self.advance(t, X, u1, plants=plants)
        return t, X

    def randomised(self, params: dict[str, Tensor]) -> NormalFormPlant:
        """The stacked pair with the truth's `params` (name -> [B]) per copy: shape [B, 2]."""
        model = self.model.params()
        return dataclasses.replace(
            self._plants,
            **{
                k: torch.stack([v.to(self.dtype), torch.full_like(v, float(model[k]))], dim=-1)
                for k, v in params.items()
            },
        )

    def with_truths(self, truths: list[NormalFormPlant]) -> NormalFormPlant:
        """The stacked pair with copy i's truth truths[i] (the model beside each): scalar
        parameters [B, 2], sequence parameters [B, 2, m]."""
        pairs = [stack(true, self.model, dtype=self.dtype) for true in truths]
        return dataclasses.replace(
            self._plants,
            **{k: torch.stack([getattr(p, k) for p in pairs]) for k in self.true.params()},
        )

    def truth_of(self, plants: NormalFormPlant) -> NormalFormPlant:
        """Row ORIGINAL of a stacked pair: the truth (per copy when the pair is)."""
        seq = {k for k, v in self.true.params().items() if isinstance(v, list | tuple)}
        return dataclasses.replace(
            plants,
            **{
                k: getattr(plants, k)[..., ORIGINAL, :] if k in seq else getattr(plants, k)[..., 0]
                for k in self.true.params()
            },
        )

    def error(self, X: Tensor) -> Tensor:
        return X[..., ORIGINAL, :] - X[..., SIMPLIFIED, :]

    def sigma(self, X: Tensor) -> Tensor:
        """σ = Σ a_i e_i on the error system."""
        return sigma(self.smc.a, self.error(X))

    def sigma_hat(self, t: Tensor, X: Tensor, reference: Reference | None = None) -> Tensor:
        """σ̂ of the simplified closed loop (its tracking surface)."""
        return self.smc.sigma(t, X[..., SIMPLIFIED, :], reference)

    def reference_of(self, reference: Reference | None = None) -> Reference:
        """The reference a copy tracks: the given per-copy one, else the designed one."""
        return self.smc.reference if reference is None else reference


DTYPES = {"float64": torch.float64, "float32": torch.float32}


def make_coupled(
    cfg,
    true: NormalFormPlant,
    model: NormalFormPlant,
    smc: NominalSMC,
    oracle: OracleSMC | None = None,
    law: ControlLaw | None = None,
    compile: bool | None = None,
    uncertainty: Uncertainty = NONE,
) -> CoupledPlants:
    """The coupled plants under the simulation settings of the `env` node; the law on the
    original plant is `law`, else the oracle if given, else the nominal law."""
    from rlsmc.runtime.validate import check_node
    from rlsmc.sim.config import EnvConfig  # it imports DTYPES from here

    check_node(cfg, EnvConfig, "env")
    return CoupledPlants(
        true,
        model,
        smc,
        ts=float(cfg.ts),
        substeps=int(cfg.substeps),
        integrator=cfg.integrator,
        law=law if law is not None else "oracle" if oracle is not None else "nominal",
        oracle=oracle,
        dtype=DTYPES[cfg.dtype],
        compile=bool(cfg.compile) if compile is None else compile,
        uncertainty=uncertainty,
    )
