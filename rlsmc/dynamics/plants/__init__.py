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
from rlsmc.runtime.errors import ConfigError
from rlsmc.runtime.keys import Options, ge, key, node
from rlsmc.runtime.validate import check_node

PLANTS: dict[str, type[NormalFormPlant]] = {
    "mass_spring_damper": MassSpringDamper,
    "polynomial_chain": PolynomialChain,
    "inverted_pendulum": InvertedPendulum,
    "duffing": Duffing,
    "strict_feedback": StrictFeedback,
}


@node
class PlantConfig:
    """The `plant` node (conf/plant/*.yaml); truth and model hold the parameters of the class
    PLANTS[name] (its dataclass fields are their declaration; `positive` and `validate` their
    rules)."""

    name: str
    truth: Any
    model: Any
    mismatch: float = key(ge(0))  # the truth simulated = model + mismatch·(truth − model)


PLANT = Options(PLANTS, template=PlantConfig, chosen=("truth", "model"))


def make_plants(cfg: DictConfig | dict[str, Any]) -> tuple[NormalFormPlant, NormalFormPlant]:
    """(true plant as simulated, simplified model) from a `plant` config node."""
    check_node(cfg, PLANT, "plant")
    node = OmegaConf.to_container(cfg, resolve=True) if isinstance(cfg, DictConfig) else dict(cfg)
    cls = PLANTS[node["name"]]
    true, model = (_build(cls, node[k], f"plant.{k}") for k in ("truth", "model"))
    scale = node.get("mismatch", 1.0)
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


def _build(cls: type[NormalFormPlant], params: dict, where: str) -> NormalFormPlant:
    try:
        return cls(**params)
    except (TypeError, ValueError) as err:
        raise ConfigError(f"{where}: {err}") from None


__all__ = [
    "PLANT",
    "PLANTS",
    "Duffing",
    "InvertedPendulum",
    "MassSpringDamper",
    "NormalFormPlant",
    "PlantConfig",
    "PolynomialChain",
    "StrictFeedback",
    "interpolate",
    "make_plants",
    "stack",
]
