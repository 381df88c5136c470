"""Reference signals y(t) with analytic derivatives y, y', …, y^(order) (Remark 2 needs y^(n)).

Every reference maps t (any shape) to a tensor of shape t.shape + (order + 1,).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import torch
from torch import Tensor

from rlsmc.runtime.keys import Options


class Reference:
    def derivatives(self, t: Tensor, order: int) -> Tensor:
        raise NotImplementedError

    def __call__(self, t: Tensor) -> Tensor:
        return self.derivatives(t, 0)[..., 0]


@dataclasses.dataclass
class Sine(Reference):
    """y = offset + amplitude·sin(omega·t + phase). The paper's y = sin t − 1 is the default."""

    amplitude: float = 1.0
    omega: float = 1.0
    phase: float = 0.0
    offset: float = -1.0

    def derivatives(self, t: Tensor, order: int) -> Tensor:
        arg = self.omega * t + self.phase
        # d^k/dt^k sin(arg) = omega^k · sin(arg + k·π/2)
        out = [
            self.amplitude * self.omega**k * torch.sin(arg + k * math.pi / 2)
            for k in range(order + 1)
        ]
        out[0] = out[0] + self.offset
        return torch.stack(out, dim=-1)


@dataclasses.dataclass
class SumOfSines(Reference):
    """y = offset + Σ_j amplitudes[j]·sin(omegas[j]·t + phases[j])."""

    amplitudes: Sequence[float]
    omegas: Sequence[float]
    phases: Sequence[float] | None = None
    offset: float = 0.0

    def __post_init__(self) -> None:
        if self.phases is None:
            self.phases = [0.0] * len(self.amplitudes)
        if not len(self.amplitudes) == len(self.omegas) == len(self.phases):
            raise ValueError("reference.amplitudes, omegas and phases must have equal lengths")

    def derivatives(self, t: Tensor, order: int) -> Tensor:
        terms = [
            Sine(a, w, p, 0.0).derivatives(t, order)
            for a, w, p in zip(self.amplitudes, self.omegas, self.phases, strict=True)
        ]
        out = torch.stack(terms).sum(0)
        out[..., 0] += self.offset
        return out


@dataclasses.dataclass
class Constant(Reference):
    """y = value (a set-point); every derivative is zero."""

    value: float = 0.0

    def derivatives(self, t: Tensor, order: int) -> Tensor:
        out = torch.zeros(*t.shape, order + 1, dtype=t.dtype, device=t.device)
        out[..., 0] = self.value
        return out


@dataclasses.dataclass
class SmoothStep(Reference):
    """y = start + (end − start)·(1 + tanh((t − t0)/width))/2, a smooth ramp from start to end.

    Derivatives use d tanh/ds = 1 − tanh²: the k-th derivative of tanh is a polynomial P_k in
    tanh, with P_{k+1}(T) = P_k'(T)·(1 − T²).
    """

    start: float = 0.0
    end: float = 1.0
    t0: float = 1.0
    width: float = 0.5

    def derivatives(self, t: Tensor, order: int) -> Tensor:
        s = (t - self.t0) / self.width
        tanh = torch.tanh(s)
        half_span = (self.end - self.start) / 2
        poly = [0.0, 1.0]  # coefficients of P_0(T) = T, lowest power first
        out = [self.start + half_span * (1 + tanh)]
        for k in range(1, order + 1):
            # P' · (1 − T²)
            deriv = [i * c for i, c in enumerate(poly)][1:]
            poly = [0.0] * (len(deriv) + 2)
            for i, c in enumerate(deriv):
                poly[i] += c
                poly[i + 2] -= c
            value = sum(c * tanh**i for i, c in enumerate(poly) if c != 0.0)
            out.append(half_span * value / self.width**k)
        return torch.stack([torch.as_tensor(o, dtype=t.dtype).expand_as(t) for o in out], dim=-1)


REFERENCES: dict[str, type[Reference]] = {
    "sine": Sine,
    "sum_of_sines": SumOfSines,
    "constant": Constant,
    "smooth_step": SmoothStep,
}
REFERENCE = Options(REFERENCES)  # the `reference` group: name + the chosen class's fields


def make_reference(cfg) -> Reference:
    """A reference from its config node: `name` picks the class (the REFERENCE registry), the
    other keys are its dataclass fields, which declare them."""
    from omegaconf import OmegaConf

    from rlsmc.runtime.errors import ConfigError
    from rlsmc.runtime.validate import check_node

    check_node(cfg, REFERENCE, "reference")
    node = (
        dict(OmegaConf.to_container(cfg, resolve=True)) if not isinstance(cfg, dict) else dict(cfg)
    )
    name = node.pop("name")
    try:
        return REFERENCES[name](**node)
    except (TypeError, ValueError) as err:
        raise ConfigError(f"reference: {err}") from None
