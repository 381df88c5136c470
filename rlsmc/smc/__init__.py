"""Nominal SMC synthesis on the simplified model, and the oracle on the true plant."""

from __future__ import annotations

import torch

from rlsmc.errors import ConfigError
from rlsmc.smc.nominal import NominalSMC
from rlsmc.smc.oracle import OracleSMC
from rlsmc.smc.surface import as_coefficients, sigma, validate_surface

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


__all__ = [
    "NominalSMC",
    "OracleSMC",
    "as_coefficients",
    "make_oracle",
    "make_smc",
    "sigma",
    "validate_surface",
]
