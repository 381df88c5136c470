"""Normal-form plants: x_i' = x_{i+1} (i < n), x_n' = f(t, x) + g(t, x)·u (paper eq. 1-2).

A plant is a set of scalar parameters and the two functions f and g. Parameters may be floats
or tensors; tensors broadcast against the state's leading dims, which is how the original and
the simplified plant are simulated as one stacked batch (see `stack`).
"""

from __future__ import annotations

import dataclasses
from typing import ClassVar

import torch
from torch import Tensor

G_MIN = 1e-9  # |g(0)| below this counts as zero: u cannot act on the plant


@dataclasses.dataclass
class NormalFormPlant:
    """Base class. Subclasses are dataclasses of parameters and implement `f` and `g`.

    `x` has shape [..., n]; `t` broadcasts against `x[..., 0]`. Both return shape `x.shape[:-1]`.
    """

    order: ClassVar[int]
    positive: ClassVar[tuple[str, ...]] = ()  # parameters that must be > 0

    def f(self, t: Tensor, x: Tensor) -> Tensor:
        raise NotImplementedError

    def g(self, t: Tensor, x: Tensor) -> Tensor:
        raise NotImplementedError

    def f_and_g(self, t: Tensor, x: Tensor) -> tuple[Tensor, Tensor]:
        """(f, g) together: plants that share work between them override it."""
        return self.f(t, x), self.g(t, x)

    def dynamics(self, t: Tensor, x: Tensor, u: Tensor) -> Tensor:
        """dx/dt for the normal form with input `u` (shape x.shape[:-1])."""
        xn_dot = self.f(t, x) + self.g(t, x) * u
        return torch.cat([x[..., 1:], xn_dot.unsqueeze(-1)], dim=-1)

    def params(self) -> dict[str, float | Tensor]:
        return {fld.name: getattr(self, fld.name) for fld in dataclasses.fields(self)}

    def validate(self, where: str) -> None:
        """Raise ValueError naming the parameter that breaks a rule: `positive` ones > 0, and
        |g(0)| > G_MIN (an input that cannot act: no control, and the nominal law divides by g)."""
        for name in self.positive:
            value = torch.as_tensor(getattr(self, name))
            if not bool((value > 0).all()):
                raise ValueError(f"{where}.{name}={_fmt(value)}: must be > 0")
        zero = torch.zeros((), dtype=torch.float64)
        g0 = self.g(zero, torch.zeros(self.order, dtype=torch.float64))
        if not bool((g0.abs() > G_MIN).all()):
            params = ", ".join(f"{k}={_fmt(torch.as_tensor(v))}" for k, v in self.params().items())
            raise ValueError(
                f"{where}: g(0)={_fmt(g0)} with {params}: |g| must be > {G_MIN:g}"
                " (the input could not act on the plant; the nominal law divides by g)"
            )


def _fmt(value: Tensor) -> str:
    return f"{value.item():g}" if value.numel() == 1 else str(value.tolist())


def interpolate(model: NormalFormPlant, true: NormalFormPlant, scale: float) -> NormalFormPlant:
    """Parameters moved from the model's (scale 0) to the truth's (scale 1); >1 extrapolates."""
    if type(model) is not type(true):
        raise TypeError("mismatch interpolation needs the same plant class for model and truth")
    mp, tp = model.params(), true.params()
    return type(model)(**{k: _lerp(mp[k], tp[k], scale) for k in mp})


def _lerp(a, b, s):
    if isinstance(a, list | tuple):
        return [_lerp(ai, bi, s) for ai, bi in zip(a, b, strict=True)]
    return a + s * (b - a)


def stack(*plants: NormalFormPlant, dtype: torch.dtype = torch.float64) -> NormalFormPlant:
    """One plant whose parameters have a trailing axis of len(plants).

    Evaluated on a state of shape [B, len(plants), n], row j follows plants[j].
    """
    cls = type(plants[0])
    if any(type(p) is not cls for p in plants):
        raise TypeError("stacked plants must share one class")
    names = plants[0].params().keys()
    return cls(
        **{k: torch.tensor([_floats(p.params()[k]) for p in plants], dtype=dtype) for k in names}
    )


def _floats(v):
    return [float(x) for x in v] if isinstance(v, list | tuple) else float(v)
