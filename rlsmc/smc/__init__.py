from rlsmc.smc.nominal import NominalSMC
from rlsmc.smc.oracle import OracleSMC
from rlsmc.smc.surface import as_coefficients, sigma, validate_surface

__all__ = ["NominalSMC", "OracleSMC", "as_coefficients", "sigma", "validate_surface"]
