"""scripts/evaluate.py's job: build a controller from config, roll it out, write results."""

from __future__ import annotations

from pathlib import Path
from typing import Any, ClassVar

import torch
from omegaconf import DictConfig

from rlsmc.config.schema import EVALUATE, TrainConfig, validate_config
from rlsmc.control import LAWS
from rlsmc.evaluation.policy_io import load_policy
from rlsmc.evaluation.rollout import (
    Controller,
    evaluate_start,
    make_tolerances,
    rollout_starts,
    start_metrics,
    write_evaluation,
    zero_policy,
)
from rlsmc.evaluation.suite_eval import SuiteEvaluator
from rlsmc.evaluation.suites import make_suite
from rlsmc.runtime.errors import ConfigError
from rlsmc.runtime.io import write_json
from rlsmc.runtime.keys import key, node, one_of
from rlsmc.sim.physics import make_loop, make_physics

CONTROLLERS = (*LAWS, "policy")  # the `controller` group's registry


@node
class PolicyConfig:
    run_dir: str | None  # with controller=policy: a run dir holding policy.pt and policy.json


@node
class EvaluateConfig(TrainConfig):
    """conf/evaluate.yaml: the training config plus what to evaluate."""

    entry: ClassVar[str] = EVALUATE

    controller: str = key(one_of(CONTROLLERS))
    policy: PolicyConfig
    # suite=<name>: the node of conf/suite/<name>.yaml (checked by make_suite); absent with
    # suite=null
    suite: Any = key(default=None)


def make_controller(cfg: DictConfig) -> Controller:
    """cfg.controller: a law of rlsmc.control.LAWS, or `policy` (the nominal law + a trained
    run's u1)."""
    if cfg.controller != "policy":
        return Controller(cfg.controller, cfg.controller, zero_policy)
    module, _ = load_policy(cfg.policy.run_dir, list(cfg.env.features))

    def policy(obs: torch.Tensor) -> torch.Tensor:
        return module(obs).reshape(-1)

    return Controller("policy", "nominal", policy)


def evaluate(cfg: DictConfig) -> dict:
    """Evaluate cfg.controller from cfg.eval.x0 (flat metrics, trajectory.csv) and from every
    named start of cfg.eval.starts (metrics.json: starts.<name>); with suite=<name> also on the
    suite's cases (suite_<name>.json; metrics.json: suites.<name>, its aggregates); writes
    into the run dir."""
    validate_config(cfg, EvaluateConfig)
    torch.set_num_threads(int(cfg.threads))
    controller = make_controller(cfg)
    physics = make_physics(cfg)
    loop = make_loop(cfg, physics, law=controller.law)
    tol = make_tolerances(cfg.eval)
    for name in ("x0", "xhat0"):
        value = cfg.eval[name]
        if value is not None and len(value) != loop.order:
            raise ConfigError(f"eval.{name}={list(value)}: needs {loop.order} values")
    starts = {name: list(x0) for name, x0 in cfg.eval.starts.items()}
    for name, x0 in starts.items():
        if len(x0) != loop.order:
            raise ConfigError(f"eval.starts.{name}={x0}: needs {loop.order} values")
    horizon = int(cfg.eval.horizon)
    suite = make_suite(cfg.suite, cfg) if cfg.get("suite") is not None else None
    traj, metrics = evaluate_start(
        loop, controller.policy, cfg.env, cfg.eval.x0, cfg.eval.xhat0, horizon, tol
    )
    metrics["controller"] = cfg.controller
    named = rollout_starts(loop, controller.policy, starts, cfg.eval.xhat0, horizon, cfg.env)
    metrics["starts"] = {name: start_metrics(loop, tr, tol) for name, tr in named.items()}
    if suite is not None:
        nominal = make_loop(cfg, physics, law="nominal", compile=False)
        threshold = float(cfg.trainer.threshold_rms_e1)
        ev = SuiteEvaluator(suite, loop, nominal, horizon, cfg.env, tol, threshold)
        report = ev(controller.policy, cfg.controller)
        write_json(Path(cfg.paths.output_dir) / f"suite_{suite.name}.json", report)
        metrics["suites"] = {suite.name: report["aggregates"]}
    write_evaluation(cfg.paths.output_dir, traj, metrics)
    return metrics
