"""Builders of the model-based parts from the composed config: plants, reference, SMC, loop."""

from __future__ import annotations

import dataclasses

from omegaconf import DictConfig

from rlsmc.coupled import CoupledPlants, make_coupled
from rlsmc.plants import NormalFormPlant, make_plants
from rlsmc.reference import Reference, make_reference
from rlsmc.smc import NominalSMC, make_oracle, make_smc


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


def make_loop(cfg: DictConfig, physics: Physics, law: str = "nominal") -> CoupledPlants:
    """The coupled plants with the nominal law (or the oracle) on the original plant."""
    oracle = make_oracle(cfg.smc, physics.true) if law == "oracle" else None
    return make_coupled(cfg.env, physics.true, physics.model, physics.smc, oracle)
