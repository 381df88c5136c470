"""Sliding-mode control: surface, nominal SMC synthesis, oracle, laws on the original plant.

The builders here read the `smc` node (rlsmc/control/laws.py holds the laws)."""

from __future__ import annotations

import torch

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

G_MIN = 1e-9  # |g| of the simplified model at x = 0 below this counts as zero


def make_smc(cfg, model, reference) -> NominalSMC:
    """The nominal SMC on the simplified model from the `smc` node (surface, mu)."""
    surface = [float(a) for a in cfg.surface]
    try:
        validate_surface(surface, model.order)
    except ValueError as err:
        raise ConfigError(str(err)) from None
    if not float(cfg.mu) > 0:
        raise ConfigError(f"smc.mu={cfg.mu}: must be > 0")
    g0 = model.g(torch.zeros(()), torch.zeros(model.order, dtype=torch.float64))
    if not bool((g0.abs() > G_MIN).all()):
        raise ConfigError(
            f"plant.model: g(0)={g0.item():g}: |g| must be > {G_MIN:g}"
            " (the nominal law divides by g)"
        )
    return NominalSMC(model, reference, as_coefficients(surface), float(cfg.mu))


def make_oracle(cfg, true) -> OracleSMC:
    """The SMC on the TRUE plant (perfect knowledge), from the same `smc` node."""
    if not float(cfg.oracle_eta) > 0:
        raise ConfigError(f"smc.oracle_eta={cfg.oracle_eta}: must be > 0")
    return OracleSMC(true, as_coefficients([float(a) for a in cfg.surface]), float(cfg.oracle_eta))


def _positive(node, key: str, where: str) -> float:
    value = node[key]
    if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0:
        raise ConfigError(f"{where}.{key}={value!r}: must be a number > 0")
    return float(value)


def make_law(name: str, cfg, true, model, smc: NominalSMC) -> ControlLaw:
    """The law `name` on the original plant from the `smc` node (gains under smc.<name>)."""
    if name not in LAWS:
        raise ConfigError(f"controller={name!r}: must be one of {', '.join(LAWS)}")
    if name == "nominal":
        return NominalLaw()
    if name == "oracle":
        return OracleLaw(model, make_oracle(cfg, true))
    node, where = cfg[name], f"smc.{name}"
    if name == "boundary_layer":
        return BoundaryLayerLaw(smc, _positive(node, "gain", where), _positive(node, "phi", where))
    return SuperTwistingLaw(smc, _positive(node, "k1", where), _positive(node, "k2", where))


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
