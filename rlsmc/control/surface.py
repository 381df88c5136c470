"""Sliding surface σ = Σ a_i e_i (paper eq. 5), with its stability check.

On σ = 0 the error obeys a_n e^(n-1) + … + a_2 e' + a_1 e = 0, so the surface is stable iff the
polynomial a_n s^(n-1) + … + a_2 s + a_1 is Hurwitz. For n = 2 that is a_1, a_2 > 0; for n ≥ 3
positive coefficients are necessary but not sufficient, so the roots are checked.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch
from torch import Tensor


def surface_roots(coefficients: Sequence[float]) -> np.ndarray:
    a = np.asarray(coefficients, dtype=float)
    return np.roots(a[::-1]) if len(a) > 1 else np.array([])


def validate_surface(coefficients: Sequence[float], order: int, where: str = "smc.surface") -> None:
    a = list(coefficients)
    if len(a) != order:
        raise ValueError(f"{where}={a}: needs {order} coefficients, one per state")
    if any(not np.isfinite(c) or c <= 0 for c in a):
        raise ValueError(f"{where}={a}: every a_i must be > 0")
    roots = surface_roots(a)
    if len(roots) and not (roots.real < 0).all():
        raise ValueError(
            f"{where}={a}: surface polynomial is not Hurwitz (roots {np.round(roots, 4).tolist()})"
        )


def sigma(coefficients: Tensor, e: Tensor) -> Tensor:
    """σ = Σ a_i e_i over the last axis, in e's dtype."""
    return (e * coefficients.to(e.dtype)).sum(-1)


def as_coefficients(coefficients: Sequence[float], dtype: torch.dtype = torch.float64) -> Tensor:
    return torch.tensor([float(c) for c in coefficients], dtype=dtype)
