"""Builders of the model-based parts from the composed config: plants, reference, SMC, loop."""

from __future__ import annotations

import dataclasses

from omegaconf import DictConfig

from rlsmc.control import NominalSMC, make_law, make_smc
from rlsmc.dynamics.plants import NormalFormPlant, make_plants
from rlsmc.dynamics.reference import Reference, make_reference
from rlsmc.dynamics.uncertainty import make_uncertainty
from rlsmc.runtime.errors import ConfigError
from rlsmc.sim.coupled import CoupledPlants, make_coupled


@dataclasses.dataclass
class Physics:
    true: NormalFormPlant
    model: NormalFormPlant
    reference: Reference
    smc: NominalSMC


def make_physics(cfg: DictConfig) -> Physics:
    true, model = make_plants(cfg.plant)
    reference = make_reference(cfg.reference)
    return Physics(true, model, reference, make_smc(cfg.smc, model, reference))


def make_loop(
    cfg: DictConfig, physics: Physics, law: str = "nominal", compile: bool | None = None
) -> CoupledPlants:
    """The coupled plants with the law `law` (rlsmc.control.LAWS) on the original plant, under the
    `uncertainty` node's models; `compile` overrides env.compile (train's evaluation rollouts
    stay eager: one compilation per batch size)."""
    control_law = make_law(law, cfg.smc, physics.true, physics.model, physics.smc)
    uncertainty = make_uncertainty(cfg.get("uncertainty"), physics.true)
    features = list(cfg.env.features)
    if "d_hat" in features and uncertainty.noise_std:
        raise ConfigError(
            f"env.features={features}: d_hat needs uncertainty.noise_std=0, not"
            f" {uncertainty.noise_std:g} (it differences the true x_n)"
        )
    return make_coupled(
        cfg.env,
        physics.true,
        physics.model,
        physics.smc,
        law=control_law,
        compile=compile,
        uncertainty=uncertainty,
    )
