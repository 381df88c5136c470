"""The plant library and its builder."""

from __future__ import annotations

from typing import Any

from omegaconf import DictConfig, OmegaConf

from rlsmc.dynamics.plants.base import NormalFormPlant, interpolate, stack
from rlsmc.dynamics.plants.chain import PolynomialChain
from rlsmc.dynamics.plants.duffing import Duffing
from rlsmc.dynamics.plants.mass_spring_damper import MassSpringDamper
from rlsmc.dynamics.plants.pendulum import InvertedPendulum
from rlsmc.dynamics.plants.strict_feedback import StrictFeedback
from rlsmc.runtime.errors import ConfigError, check_keys, construct

PLANTS: dict[str, type[NormalFormPlant]] = {
    "mass_spring_damper": MassSpringDamper,
    "polynomial_chain": PolynomialChain,
    "inverted_pendulum": InvertedPendulum,
    "duffing": Duffing,
    "strict_feedback": StrictFeedback,
}


def make_plants(cfg: DictConfig | dict[str, Any]) -> tuple[NormalFormPlant, NormalFormPlant]:
    """(true plant as simulated, simplified model) from a `plant` config node."""
    node = OmegaConf.to_container(cfg, resolve=True) if isinstance(cfg, DictConfig) else dict(cfg)
    check_keys(node, {"name", "truth", "model", "mismatch"}, "plant")
    name = node.get("name")
    if name not in PLANTS:
        raise ConfigError(f"plant.name={name!r}: unknown plant (known: {', '.join(PLANTS)})")
    cls = PLANTS[name]
    true = construct(cls, node["truth"], "plant.truth")
    model = construct(cls, node["model"], "plant.model")
    scale = node.get("mismatch", 1.0)
    if not isinstance(scale, int | float) or scale < 0:
        raise ConfigError(f"plant.mismatch={scale!r}: must be a number >= 0")
    for plant, where in ((true, "plant.truth"), (model, "plant.model")):
        try:
            plant.validate(where)
        except ValueError as err:
            raise ConfigError(str(err)) from None
    true = interpolate(model, true, float(scale))
    try:
        true.validate("plant.truth")
    except ValueError as err:  # a valid truth and model, but the mismatch extrapolates too far
        raise ConfigError(f"plant.mismatch={scale:g}: the simulated truth breaks {err}") from None
    if true.order != model.order:
        raise ConfigError(f"plant.model: order {model.order} differs from the truth's {true.order}")
    return true, model


__all__ = [
    "PLANTS",
    "Duffing",
    "InvertedPendulum",
    "MassSpringDamper",
    "NormalFormPlant",
    "PolynomialChain",
    "StrictFeedback",
    "interpolate",
    "make_plants",
    "stack",
]
