"""References drawn per episode and env copy from a family (env.reference_draws, docs/training.md):
training on many references rather than the one it is evaluated on.

The node maps reference classes (rlsmc.dynamics.reference.REFERENCES) to their draws:

    sine: {weight: 1.0, amplitude: [0.7, 1.5], omega: [0.7, 2.0], offset: [-1.5, 0.0]}
    smooth_step: {weight: 0.25, start: [-1.0, 0.0], end: [0.0, 1.0], t0: 1.0}

A copy's class is drawn with probability weight / Σ weights (weight defaults to 1), then every
[low, high] field uniformly; a number fixes a field; a field not given keeps the run's reference
value when it is of that class, else the class's default. Only scalar fields can be drawn.
`design: {weight: w}` is the run's own reference, unchanged (it takes no fields): a share of the
copies keeps the trajectory the method is designed for while the rest see the family.

A draw is one row of floats: [class index, the fields of every class in order] (a copy carries
every class's fields so that one Mixture evaluates them all), so the draws travel in the env's
tensordict like the plant's (`reference_params`) and a checkpoint resumes the same episodes.
"""

from __future__ import annotations

import dataclasses
import math

import torch
from omegaconf import OmegaConf
from torch import Tensor

from rlsmc.dynamics.reference import REFERENCES, Mixture, Reference
from rlsmc.runtime.errors import ConfigError

DESIGN = "design"  # the run's own reference, as a member of the family


@dataclasses.dataclass(frozen=True)
class ReferenceFamily:
    classes: tuple[type[Reference], ...]
    weights: tuple[float, ...]
    fields: tuple[tuple[str, ...], ...]  # per class, its fields in order
    values: tuple[dict[str, float | tuple[float, float]], ...]  # fixed value or (low, high)

    @property
    def width(self) -> int:
        return 1 + sum(len(f) for f in self.fields)

    def draw(self, count: int, generator: torch.Generator, dtype: torch.dtype) -> Tensor:
        """[count, width] draws: the class (inverse CDF of one uniform when there are several),
        then each class's ranged fields uniformly, in the node's order."""
        cols = [torch.zeros(count, dtype=dtype)]
        if len(self.classes) > 1:
            u = torch.rand(count, generator=generator, dtype=dtype)
            cdf = torch.tensor(self.weights, dtype=dtype).cumsum(0) / math.fsum(self.weights)
            cols[0] = torch.searchsorted(cdf[:-1].contiguous(), u, right=True).to(dtype)
        for names, values in zip(self.fields, self.values, strict=True):
            for name in names:
                v = values[name]
                if isinstance(v, tuple):
                    u = torch.rand(count, generator=generator, dtype=dtype)
                    cols.append(v[0] + (v[1] - v[0]) * u)
                else:
                    cols.append(torch.full((count,), v, dtype=dtype))
        return torch.stack(cols, dim=-1)

    def reference(self, draws: Tensor) -> Reference:
        """The per-copy reference of draws [B, width]."""
        parts, j = [], 1
        for cls, names in zip(self.classes, self.fields, strict=True):
            parts.append(cls(**{n: draws[:, j + i] for i, n in enumerate(names)}))
            j += len(names)
        if len(parts) == 1:
            return parts[0]
        return Mixture(parts, draws[:, 0].to(torch.int64))


def reference_family_of(draws, run_reference: Reference) -> ReferenceFamily | None:
    """The family of the env.reference_draws setting (a dict or an OmegaConf node), or None."""
    if draws is None:
        return None
    if OmegaConf.is_config(draws):
        draws = OmegaConf.to_container(draws, resolve=True)
    return make_reference_family(draws, run_reference)


def make_reference_family(node, run_reference: Reference) -> ReferenceFamily:
    """The family of an env.reference_draws node (see the module docstring), checked."""
    where = "env.reference_draws"
    if not isinstance(node, dict) or not node:
        raise ConfigError(f"{where}={node!r}: must map reference names to their draws")
    classes, weights, fields, values = [], [], [], []
    for name, spec in node.items():
        if name != DESIGN and name not in REFERENCES:
            known = ", ".join((*REFERENCES, DESIGN))
            raise ConfigError(f"{where}.{name}: unknown reference (known: {known})")
        spec = dict(spec or {})
        cls = type(run_reference) if name == DESIGN else REFERENCES[name]
        weight = spec.pop("weight", 1.0)
        if name == DESIGN and spec:
            raise ConfigError(
                f"{where}.{DESIGN}.{next(iter(spec))}: the run's own reference takes only a weight"
            )
        if isinstance(weight, bool) or not isinstance(weight, int | float) or not weight > 0:
            raise ConfigError(f"{where}.{name}.weight={weight!r}: must be a number > 0")
        base = _base(cls, run_reference, f"{where}.{name}")
        for key, v in spec.items():
            if key not in base:
                raise ConfigError(
                    f"{where}.{name}.{key}: not a scalar field of {name} ({', '.join(base)})"
                )
            base[key] = _value(v, f"{where}.{name}.{key}")
        low = base.get("width", 1.0)  # SmoothStep divides by its width
        if not (low[0] if isinstance(low, tuple) else low) > 0:
            raise ConfigError(f"{where}.{name}.width={spec.get('width')!r}: must be > 0")
        classes.append(cls)
        weights.append(float(weight))
        fields.append(tuple(base))
        values.append(base)
    return ReferenceFamily(tuple(classes), tuple(weights), tuple(fields), tuple(values))


def _base(cls, run_reference: Reference, where: str) -> dict:
    """The scalar fields of cls with their values when not drawn."""
    out = {}
    for f in dataclasses.fields(cls):
        if isinstance(run_reference, cls):
            value = getattr(run_reference, f.name)
        elif f.default is not dataclasses.MISSING:
            value = f.default
        else:
            raise ConfigError(f"{where}: {f.name} has no default; only scalar fields are drawn")
        if isinstance(value, list | tuple) or value is None:
            raise ConfigError(f"{where}: {cls.__name__} has a sequence field ({f.name})")
        out[f.name] = float(value)
    return out


def _value(v, where: str) -> float | tuple[float, float]:
    def num(x):
        return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)

    if num(v):
        return float(v)
    if isinstance(v, list | tuple) and len(v) == 2 and all(map(num, v)) and v[0] <= v[1]:
        return (float(v[0]), float(v[1]))
    raise ConfigError(f"{where}={v!r}: must be a number or [low, high] with low <= high")
