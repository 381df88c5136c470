"""Uncertainty models on the original plant and its measurement (docs/plants.md), from the
`uncertainty` node (conf/uncertainty/; `none` is the default and changes nothing).

On the original plant the last state equation becomes

    x_n' = F(t, x) + Δf(t, x) + G(t, x)·(1 + δg(t, x))·(sat(u) + d(t))

with Δf = A_f sin(ω_f t) + Σ l_i x_i + Σ c_i x_i³ (time-varying and state-dependent),
δg = A_g sin(ω_g t) + Σ k_i tanh(x_i), |δg| ≤ A_g + Σ|k_i| < 1 (so G never changes sign; the
multiplicative form is Δg = G·δg), sat the actuator's saturation and d(t) = d0 + A_d sin(ω_d t)
a matched disturbance entering with the input. The simplified model never sees any of it.
The measurement of x carries Gaussian noise of std `noise_std` (seeded, see `measure`); x̂, the
reference and t are exact. `randomise` redraws plant.truth parameters per episode and copy in
the training env (rlsmc/training/env.py), uniformly in [low, high].
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import torch
from omegaconf import OmegaConf
from torch import Tensor

from rlsmc.dynamics.plants.base import NormalFormPlant
from rlsmc.runtime.errors import ConfigError
from rlsmc.runtime.keys import ge, gt, key, node
from rlsmc.runtime.validate import check_node

Groups = Sequence[tuple[int, torch.Generator]]  # rows of a batch, each with its own generator


# -- the `uncertainty` node (conf/uncertainty/none.yaml), each key declared once ----------------
@node
class DeltaFConfig:
    amplitude: float
    omega: float
    linear: list[float] | None  # one coefficient per state
    cubic: list[float] | None


@node
class DeltaGConfig:
    amplitude: float
    omega: float
    tanh: list[float] | None


@node
class DisturbanceConfig:
    constant: float
    amplitude: float
    omega: float


@node
class UncertaintyConfig:
    delta_f: DeltaFConfig
    delta_g: DeltaGConfig  # |amplitude| + Σ|tanh_i| < 1: checked by make_uncertainty
    disturbance: DisturbanceConfig
    noise_std: float = key(ge(0))
    saturation: float | None = key(gt(0))
    randomise: dict[str, list[float]]  # plant.truth parameter: [low, high]


@dataclasses.dataclass
class Uncertainty:
    f_amplitude: float = 0.0
    f_omega: float = 1.0
    f_linear: tuple[float, ...] | None = None
    f_cubic: tuple[float, ...] | None = None
    g_amplitude: float = 0.0
    g_omega: float = 1.0
    g_tanh: tuple[float, ...] | None = None
    d_constant: float = 0.0
    d_amplitude: float = 0.0
    d_omega: float = 1.0
    noise_std: float = 0.0
    saturation: float | None = None
    randomise: dict[str, tuple[float, float]] = dataclasses.field(default_factory=dict)

    @property
    def acts_on_dynamics(self) -> bool:
        """Whether Δf or δg is non-zero (the input side is handled by `actuate`)."""
        return bool(
            self.f_amplitude or self.g_amplitude or self.f_linear or self.f_cubic or self.g_tanh
        )

    def disturbance(self, t: Tensor) -> Tensor:
        return self.d_constant + self.d_amplitude * torch.sin(self.d_omega * t)

    def actuate(self, t: Tensor, u: Tensor) -> Tensor:
        """What reaches the plant for the commanded u: sat(u) + d(t)."""
        if self.saturation is not None:
            u = u.clamp(-self.saturation, self.saturation)
        if self.d_constant or self.d_amplitude:
            u = u + self.disturbance(t)
        return u

    def delta_f(self, t: Tensor, x: Tensor) -> Tensor:
        out = self.f_amplitude * torch.sin(self.f_omega * t) * x.new_ones(x.shape[:-1])
        if self.f_linear is not None:
            out = out + (x * x.new_tensor(self.f_linear)).sum(-1)
        if self.f_cubic is not None:
            out = out + (x**3 * x.new_tensor(self.f_cubic)).sum(-1)
        return out

    def delta_g(self, t: Tensor, x: Tensor) -> Tensor:
        out = self.g_amplitude * torch.sin(self.g_omega * t) * x.new_ones(x.shape[:-1])
        if self.g_tanh is not None:
            out = out + (torch.tanh(x) * x.new_tensor(self.g_tanh)).sum(-1)
        return out

    def extra(self, t: Tensor, x: Tensor, g_u: Tensor) -> Tensor:
        """Δf + δg·G·u_applied on x_n' of the original plant; g_u = G(t, x)·u_applied."""
        return self.delta_f(t, x) + self.delta_g(t, x) * g_u

    def measure(self, x: Tensor, generator: torch.Generator | Groups | None) -> Tensor:
        """x as measured: x + N(0, noise_std²) per entry, drawn from `generator`, or with
        groups [(rows, generator), …] (rows summing to x's) each group's rows from its own
        generator (a population's copies: each agent's as its single run draws them)."""
        if not self.noise_std:
            return x
        if generator is None:
            raise ValueError("uncertainty.noise_std > 0: the measurement needs a generator")
        if isinstance(generator, torch.Generator):
            noise = torch.randn(x.shape, generator=generator, dtype=x.dtype)
        else:
            parts = [
                torch.randn((rows, *x.shape[1:]), generator=g, dtype=x.dtype)
                for rows, g in generator
            ]
            noise = torch.cat(parts)
        return x + self.noise_std * noise.to(x.device)


NONE = Uncertainty()


def _opt_list(value, n: int, key: str) -> tuple[float, ...] | None:
    if value is None:
        return None
    if len(value) != n:
        raise ConfigError(f"uncertainty.{key}={list(value)}: needs {n} values, one per state")
    return tuple(float(v) for v in value)


def make_uncertainty(cfg, true: NormalFormPlant) -> Uncertainty:
    """The uncertainty models from the `uncertainty` node, checked against the true plant."""
    if cfg is None:
        return NONE
    check_node(cfg, UncertaintyConfig, "uncertainty")
    node = OmegaConf.to_container(cfg, resolve=True) if not isinstance(cfg, dict) else dict(cfg)
    n = true.order
    f, g, d = node["delta_f"], node["delta_g"], node["disturbance"]
    g_tanh = _opt_list(g["tanh"], n, "delta_g.tanh")
    bound = abs(float(g["amplitude"])) + sum(abs(v) for v in g_tanh or ())
    if not bound < 1:
        raise ConfigError(
            f"uncertainty.delta_g: |amplitude| + Σ|tanh_i| = {bound:g} must be < 1"
            " (G·(1 + δg) must keep its sign)"
        )
    sat = node["saturation"]
    std = float(node["noise_std"])
    randomise = _ranges(node["randomise"], true)
    return Uncertainty(
        f_amplitude=float(f["amplitude"]),
        f_omega=float(f["omega"]),
        f_linear=_opt_list(f["linear"], n, "delta_f.linear"),
        f_cubic=_opt_list(f["cubic"], n, "delta_f.cubic"),
        g_amplitude=float(g["amplitude"]),
        g_omega=float(g["omega"]),
        g_tanh=g_tanh,
        d_constant=float(d["constant"]),
        d_amplitude=float(d["amplitude"]),
        d_omega=float(d["omega"]),
        noise_std=std,
        saturation=None if sat is None else float(sat),
        randomise=randomise,
    )


def _ranges(node: dict, true: NormalFormPlant) -> dict[str, tuple[float, float]]:
    params = true.params()
    out = {}
    for name, rng in (node or {}).items():
        where = f"uncertainty.randomise.{name}"
        if name not in params:
            raise ConfigError(f"{where}: not a parameter of plant.truth ({', '.join(params)})")
        if isinstance(params[name], list | tuple):
            raise ConfigError(f"{where}: only scalar parameters can be randomised")
        if len(rng) != 2 or not float(rng[0]) <= float(rng[1]):
            raise ConfigError(f"{where}={list(rng)}: must be [low, high] with low <= high")
        out[name] = (float(rng[0]), float(rng[1]))
        for value in out[name]:  # the range's ends must be valid plants (m > 0, …)
            try:
                dataclasses.replace(true, **{name: value}).validate("plant.truth")
            except ValueError as err:
                raise ConfigError(f"{where}={list(rng)}: {err}") from None
    return out


def draw_parameters(
    ranges: dict[str, tuple[float, float]], count: int, generator: torch.Generator, dtype
) -> dict[str, Tensor]:
    """One uniform draw per range and copy: name -> [count]."""
    out = {}
    for name, (low, high) in ranges.items():  # dict order: fixed by the config
        u = torch.rand(count, generator=generator, dtype=dtype)
        out[name] = low + (high - low) * u
    return out
