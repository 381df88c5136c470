"""scripts/evaluate.py's job: build a controller from config, roll it out once, write results."""

from __future__ import annotations

import torch
from omegaconf import DictConfig

from rlsmc.build import make_loop, make_physics
from rlsmc.errors import ConfigError
from rlsmc.evaluate import evaluate_start, write_evaluation, zero_policy
from rlsmc.policy_io import load_policy
from rlsmc.schema import STR, TRAIN, one_of, optional, validate_config

CONTROLLERS = ("nominal", "oracle", "policy")
# conf/evaluate.yaml: the training config plus what to evaluate.
SCHEMA = {**TRAIN, "controller": one_of(CONTROLLERS), "policy": {"run_dir": optional(STR)}}


def evaluate(cfg: DictConfig) -> dict:
    """Evaluate cfg.controller from cfg.eval.x0; writes trajectory.csv and metrics.json."""
    validate_config(cfg, SCHEMA)
    if cfg.controller not in CONTROLLERS:
        raise ConfigError(f"controller={cfg.controller!r}: must be one of {', '.join(CONTROLLERS)}")
    torch.set_num_threads(int(cfg.threads))
    physics = make_physics(cfg)
    loop = make_loop(cfg, physics, law="oracle" if cfg.controller == "oracle" else "nominal")
    policy = zero_policy
    if cfg.controller == "policy":
        module, _ = load_policy(cfg.policy.run_dir, list(cfg.env.features))

        def policy(obs: torch.Tensor) -> torch.Tensor:
            return module(obs).reshape(-1)

    for key in ("x0", "xhat0"):
        value = cfg.eval[key]
        if value is not None and len(value) != loop.order:
            raise ConfigError(f"eval.{key}={list(value)}: needs {loop.order} values")
    traj, metrics = evaluate_start(
        loop, policy, cfg.env, cfg.eval.x0, cfg.eval.xhat0, int(cfg.eval.horizon)
    )
    metrics["controller"] = cfg.controller
    write_evaluation(cfg.paths.output_dir, traj, metrics)
    return metrics
