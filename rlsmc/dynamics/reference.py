"""Reference signals y(t) with analytic derivatives y, y', …, y^(order) (Remark 2 needs y^(n)).

Every reference maps t (any shape) to a tensor of shape t.shape + (order + 1,).

Per copy (evaluation suites): a field may be a tensor [B] (a sequence field of SumOfSines a
tensor [B, J]) that broadcasts along t's leading axis, t of shape [B] or [B, 1, …]; copies of
different classes are a `Mixture` (`batch_references` builds either from one reference per copy).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import torch
from torch import Tensor

from rlsmc.runtime.keys import Options


def _along(value, t: Tensor):
    """A per-copy field [B] shaped to broadcast along t's leading axis; a scalar as it is."""
    if not isinstance(value, Tensor) or value.dim() == 0:
        return value
    return value.reshape(value.shape[0], *[1] * (t.dim() - 1))


def _columns(value) -> Sequence:
    """A sequence field's entries: a per-copy tensor [B, J] as J tensors [B]."""
    return value.unbind(-1) if isinstance(value, Tensor) else value


def _count(value) -> int:
    return value.shape[-1] if isinstance(value, Tensor) else len(value)


class Reference:
    def derivatives(self, t: Tensor, order: int) -> Tensor:
        raise NotImplementedError

    def __call__(self, t: Tensor) -> Tensor:
        return self.derivatives(t, 0)[..., 0]


@dataclasses.dataclass
class Sine(Reference):
    """y = offset + amplitude·sin(omega·t + phase). The paper's y = sin t − 1 is the default."""

    amplitude: float | Tensor = 1.0
    omega: float | Tensor = 1.0
    phase: float | Tensor = 0.0
    offset: float | Tensor = -1.0

    def derivatives(self, t: Tensor, order: int) -> Tensor:
        amplitude, omega = _along(self.amplitude, t), _along(self.omega, t)
        arg = omega * t + _along(self.phase, t)
        # d^k/dt^k sin(arg) = omega^k · sin(arg + k·π/2)
        out = [amplitude * omega**k * torch.sin(arg + k * math.pi / 2) for k in range(order + 1)]
        out[0] = out[0] + _along(self.offset, t)
        return torch.stack(out, dim=-1)


@dataclasses.dataclass
class SumOfSines(Reference):
    """y = offset + Σ_j amplitudes[j]·sin(omegas[j]·t + phases[j])."""

    amplitudes: Sequence[float] | Tensor
    omegas: Sequence[float] | Tensor
    phases: Sequence[float] | Tensor | None = None
    offset: float | Tensor = 0.0

    def __post_init__(self) -> None:
        if self.phases is None:
            self.phases = [0.0] * _count(self.amplitudes)
        if not _count(self.amplitudes) == _count(self.omegas) == _count(self.phases):
            raise ValueError("reference.amplitudes, omegas and phases must have equal lengths")

    def derivatives(self, t: Tensor, order: int) -> Tensor:
        terms = [
            Sine(a, w, p, 0.0).derivatives(t, order)
            for a, w, p in zip(
                _columns(self.amplitudes), _columns(self.omegas), _columns(self.phases), strict=True
            )
        ]
        out = torch.stack(terms).sum(0)
        out[..., 0] += _along(self.offset, t)
        return out


@dataclasses.dataclass
class Constant(Reference):
    """y = value (a set-point); every derivative is zero."""

    value: float | Tensor = 0.0

    def derivatives(self, t: Tensor, order: int) -> Tensor:
        out = torch.zeros(*t.shape, order + 1, dtype=t.dtype, device=t.device)
        out[..., 0] = _along(self.value, t)
        return out


@dataclasses.dataclass
class SmoothStep(Reference):
    """y = start + (end − start)·(1 + tanh((t − t0)/width))/2, a smooth ramp from start to end.

    Derivatives use d tanh/ds = 1 − tanh²: the k-th derivative of tanh is a polynomial P_k in
    tanh, with P_{k+1}(T) = P_k'(T)·(1 − T²).
    """

    start: float | Tensor = 0.0
    end: float | Tensor = 1.0
    t0: float | Tensor = 1.0
    width: float | Tensor = 0.5

    def derivatives(self, t: Tensor, order: int) -> Tensor:
        start, width = _along(self.start, t), _along(self.width, t)
        s = (t - _along(self.t0, t)) / width
        tanh = torch.tanh(s)
        half_span = (_along(self.end, t) - start) / 2
        poly = [0.0, 1.0]  # coefficients of P_0(T) = T, lowest power first
        out = [start + half_span * (1 + tanh)]
        for k in range(1, order + 1):
            # P' · (1 − T²)
            deriv = [i * c for i, c in enumerate(poly)][1:]
            poly = [0.0] * (len(deriv) + 2)
            for i, c in enumerate(deriv):
                poly[i] += c
                poly[i + 2] -= c
            value = sum(c * tanh**i for i, c in enumerate(poly) if c != 0.0)
            out.append(half_span * value / width**k)
        return torch.stack([torch.as_tensor(o, dtype=t.dtype).expand_as(t) for o in out], dim=-1)


@dataclasses.dataclass
class Mixture(Reference):
    """Copy i follows parts[index[i]]: every part is evaluated for all B copies (its per-copy
    fields [B] hold some valid value for the copies of other parts) and each copy's row picked."""

    parts: Sequence[Reference]
    index: Tensor  # [B] int64

    def derivatives(self, t: Tensor, order: int) -> Tensor:
        outs = torch.stack([p.derivatives(t, order) for p in self.parts])  # [P, *t.shape, K]
        pick = self.index.reshape(1, -1, *[1] * (outs.dim() - 2)).expand(1, *outs.shape[1:])
        return torch.gather(outs, 0, pick)[0]


def batch_references(refs: Sequence[Reference], dtype: torch.dtype) -> Reference:
    """One reference whose copy i is refs[i]: the references of one class (and, for SumOfSines,
    one number of terms) become that class with per-copy tensor fields; several classes a
    Mixture of such parts."""
    groups: dict[tuple, list[int]] = {}
    for i, ref in enumerate(refs):
        lengths = tuple(_count(v) for v in _fields(ref).values() if isinstance(v, list | tuple))
        groups.setdefault((type(ref), lengths), []).append(i)
    parts, index = [], torch.zeros(len(refs), dtype=torch.int64)
    for j, members in enumerate(groups.values()):
        index[members] = j
        # Copies outside the group take the group's first member's (valid) values.
        source = [refs[i] if i in members else refs[members[0]] for i in range(len(refs))]
        fields = {
            name: torch.tensor([_floats(_fields(r)[name]) for r in source], dtype=dtype)
            for name in _fields(refs[members[0]])
        }
        parts.append(type(refs[members[0]])(**fields))
    return parts[0] if len(parts) == 1 else Mixture(parts, index)


def _fields(ref: Reference) -> dict:
    return {f.name: getattr(ref, f.name) for f in dataclasses.fields(ref)}


def _floats(v):
    return [float(x) for x in v] if isinstance(v, list | tuple) else float(v)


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
