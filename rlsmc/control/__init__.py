"""Sliding-mode control: surface, nominal SMC synthesis, oracle, laws on the original plant.

The builders here read the `smc` node (rlsmc/control/laws.py holds the laws)."""

from __future__ import annotations

from rlsmc.control.config import BoundaryLayerConfig, SMCConfig, SuperTwistingConfig
from rlsmc.control.laws import (
    LAWS,
    BoundaryLayerLaw,
    ControlLaw,
    NominalLaw,
    OracleLaw,
    SuperTwistingLaw,
)
from rlsmc.control.nominal import NominalSMC
from rlsmc.control.oracle import OracleSMC
from rlsmc.control.surface import as_coefficients, sigma, validate_surface
from rlsmc.runtime.errors import ConfigError
from rlsmc.runtime.validate import check_node


def make_smc(cfg, model, reference) -> NominalSMC:
    """The nominal SMC on the simplified model from the `smc` node (surface, mu); the model's
    |g| > 0 is checked with the plants (NormalFormPlant.validate: the law divides by g)."""
    check_node(cfg, SMCConfig, "smc")
    surface = [float(a) for a in cfg.surface]
    try:
        validate_surface(surface, model.order)
    except ValueError as err:
        raise ConfigError(str(err)) from None
    return NominalSMC(model, reference, as_coefficients(surface), float(cfg.mu))


def make_oracle(cfg, true) -> OracleSMC:
    """The SMC on the TRUE plant (perfect knowledge), from the same `smc` node."""
    check_node(cfg, SMCConfig, "smc")
    return OracleSMC(true, as_coefficients([float(a) for a in cfg.surface]), float(cfg.oracle_eta))


def make_law(name: str, cfg, true, model, smc: NominalSMC) -> ControlLaw:
    """The law `name` on the original plant from the `smc` node (gains under smc.<name>)."""
    if name not in LAWS:
        raise ConfigError(f"controller={name!r}: must be one of {', '.join(LAWS)}")
    if name == "nominal":
        return NominalLaw()
    if name == "oracle":
        return OracleLaw(model, make_oracle(cfg, true))
    node = cfg[name]
    if name == "boundary_layer":
        check_node(node, BoundaryLayerConfig, "smc.boundary_layer")
        return BoundaryLayerLaw(smc, float(node.gain), float(node.phi))
    check_node(node, SuperTwistingConfig, "smc.super_twisting")
    return SuperTwistingLaw(smc, float(node.k1), float(node.k2))


__all__ = [
    "LAWS",
    "ControlLaw",
    "NominalSMC",
    "OracleSMC",
    "as_coefficients",
    "make_law",
    "make_oracle",
    "make_smc",
    "sigma",
    "validate_surface",
]
