"""The training config's root declaration (conf/train.yaml and its groups) and its check.

Each key is declared once, as a field of its node's dataclass beside the builder that reads it:
env (rlsmc/sim/config.py), smc (rlsmc/control/config.py), plant and reference (registries in
rlsmc/dynamics), uncertainty (rlsmc/dynamics/uncertainty.py), the agent's groups
(rlsmc/agent/config.py), logger (rlsmc/runtime/logger.py), and here the nodes read above this
layer (eval, trainer, figures, paths). The YAML files hold the values. docs/reliability.md: how a
key is added.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable
from typing import Any, ClassVar

from omegaconf import DictConfig, OmegaConf, open_dict

from rlsmc.agent.config import (
    ACTOR,
    LOSS,
    BufferConfig,
    CriticConfig,
    ExplorationConfig,
    OptimConfig,
)
from rlsmc.config.population import check_population
from rlsmc.control.config import SMCConfig
from rlsmc.dynamics.plants import PLANT
from rlsmc.dynamics.reference import REFERENCE
from rlsmc.dynamics.uncertainty import UncertaintyConfig
from rlsmc.runtime.keys import Rule, each, ge, ge_key, gt, key, le, node, nonempty, one_of, pair
from rlsmc.runtime.logger import LoggerConfig
from rlsmc.runtime.validate import check_config, readers
from rlsmc.sim.config import EnvConfig
from rlsmc.sim.physics import make_loop, make_physics

TRAIN, EVALUATE = "train", "evaluate"  # the entry points (scripts/train.py, scripts/evaluate.py)


def _is_device(v: str) -> bool:
    kind, _, index = v.partition(":")
    return kind in ("cpu", "cuda") and (not index or index.isdigit())


DEVICE = Rule("cpu, cuda or cuda:<index>", _is_device, choice=True)


@node
class EvalConfig:
    """Deterministic evaluation (rlsmc/evaluation/rollout.py; training's periodic and final)."""

    x0: list[float] = key(only=EVALUATE)  # training evaluates from eval.starts
    xhat0: list[float] | None
    horizon: int = key(ge(1))
    starts: dict[str, list[float]]
    settle_delta: float = key(gt(0))
    reach_band: float = key(gt(0))
    compile: bool = key(only=TRAIN, default=False)  # a population's batched periodic rollout


@node
class PathsConfig:
    output_dir: str


@node
class TrainerConfig:
    """The training loop (rlsmc/training/trainer.py)."""

    episodes: int = key(ge(1))
    updates_per_step: int = key(ge(0))
    warmup_steps: int = key(ge(0), ge_key("buffer.batch_size"))
    eval_every: int = key(ge(0))
    threshold_rms_e1: float
    keep: str = key(one_of(("last", "best")))
    checkpoint_every: int = key(ge(0))
    resume: str | None
    progress: bool
    # held-out suites (conf/suite/, rlsmc/training/selection.py): selection and reports
    selection_suite: str | None = key(default=None)
    selection_key: list[str] = key(  # keep=best's order of the suite's overall aggregates
        nonempty(),
        # aggregates.SELECTION_KEYS (tests/test_suites.py holds the two equal)
        each(one_of(("median_rms_e1", "p90_rms_e1", "worst_rms_e1", "mean_group_median_rms_e1"))),
        default=["median_rms_e1", "p90_rms_e1"],
    )
    report_suites: list[str] = key(default=[])
    # keep=best: only evaluations at or after this episode may be kept (0: every one)
    select_from: int = key(ge(0), default=0)
    # the weight of each update in the average of the actor's weights that is evaluated, selected
    # and kept (rlsmc/agent/weight_average.py); 0: the trained weights themselves
    policy_average: float = key(ge(0), le(1), default=0.0)
    # a population of K agents in one process (rlsmc/training/population.py, docs/sweeps.md)
    population: int = key(ge(1), default=1)
    population_seeds: list[int] | None = key(each(ge(0)), default=None)  # null: seed, seed+1, …
    population_values: dict[str, Any] = key(default={})  # per-agent values, {env: {q_u: [..]}}


@node
class GridConfig:
    x1: list[float] = key(pair())
    x2: list[float] = key(pair())
    points: int = key(ge(2))


@node
class FiguresConfig:
    """The run's figures (rlsmc/reporting/figures.py, rlsmc/evaluation/robustness.py)."""

    write: bool
    grid: GridConfig
    mismatch_scales: list[float] = key(each(ge(0)))


@node
class TrainConfig:
    """conf/train.yaml: scripts/train.py's config."""

    entry: ClassVar[str] = TRAIN

    seed: int = key(ge(0))
    device: str = key(DEVICE)
    threads: int = key(ge(1))
    debug: bool
    tags: list[str]
    eval: EvalConfig
    paths: PathsConfig
    plant: Any = key(options=PLANT)
    reference: Any = key(options=REFERENCE)
    smc: SMCConfig
    env: EnvConfig
    uncertainty: UncertaintyConfig
    actor: Any = key(options=ACTOR, only=TRAIN)
    critic: CriticConfig = key(only=TRAIN)
    exploration: ExplorationConfig = key(only=TRAIN)
    loss: Any = key(options=LOSS, only=TRAIN)
    buffer: BufferConfig = key(only=TRAIN)
    optim: OptimConfig = key(only=TRAIN)
    trainer: TrainerConfig = key(only=TRAIN)
    logger: LoggerConfig = key(only=TRAIN)
    figures: FiguresConfig = key(only=TRAIN)


def validate_config(cfg: DictConfig, root: type = TrainConfig) -> None:
    """Raise ConfigError for the first unknown, missing, unresolvable, mistyped, non-finite or
    rule-breaking key; then write the declared default of every key no YAML set into cfg."""
    fills = check_config(cfg, root)
    if fills:
        with open_dict(cfg):
            for path, value in fills.items():
                OmegaConf.update(cfg, path, value, force_add=True)


def unread(root: type, overrides: Iterable[tuple[str, str]]) -> list[str]:
    """One warning per (key, value) override of a key that root's entry point never reads."""
    out = []
    for name, value in overrides:
        only = readers(root, name.lstrip("+~").split("."))
        if only is not None and root.entry not in only:
            out.append(
                f"{name}={value}: {root.entry} never reads it (read by {', '.join(only)} only)"
            )
    return out


@dataclasses.dataclass(frozen=True)
class Entry:
    """An entry point's config rules, for rlsmc/runtime/cli.py (launch, run)."""

    root: type

    def check(self, cfg: DictConfig) -> None:
        """The declarations, then the rules of the model-based parts (plants, surface, gains,
        uncertainty: cheap to build), so that they too fail before anything is written."""
        validate_config(cfg, self.root)
        if self.root.entry == TRAIN:
            check_population(cfg)
        make_loop(cfg, make_physics(cfg))

    def unread(self, overrides: Iterable[tuple[str, str]]) -> list[str]:
        return unread(self.root, overrides)
