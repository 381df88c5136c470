"""The trainer's deterministic evaluation of the current policy from the named starts
(`eval.starts`): one batched rollout, the per-start metrics, their eval/… scalars and figures,
and the eval_<start>/ files at the end of a run."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import torch

from rlsmc.evaluation.rollout import (
    make_tolerances,
    rollout_starts,
    start_metrics,
    write_evaluation,
)
from rlsmc.reporting.plots import closed_loop_figure
from rlsmc.runtime.errors import ConfigError
from rlsmc.runtime.logger import Logger


def eval_starts(cfg, order: int) -> dict[str, list[float]]:
    """The named starts of `eval.starts` (each `order` values; train_start required)."""
    if cfg.eval.horizon < 1:
        raise ConfigError(f"eval.horizon={cfg.eval.horizon}: must be an integer >= 1")
    starts = {name: [float(v) for v in x0] for name, x0 in cfg.eval.starts.items()}
    if "train_start" not in starts:
        raise ConfigError("eval.starts.train_start: missing (the threshold is measured there)")
    for name, x0 in starts.items():
        if len(x0) != order:
            raise ConfigError(f"eval.starts.{name}={x0}: needs {order} values")
    return starts


def evaluate_policy(
    cfg,
    loop,
    policy: Callable[[torch.Tensor], torch.Tensor],
    starts: dict[str, list[float]],
    nominal: dict,
    logger: Logger | None,
    step: int,
    out: Path | None = None,
    trajs: dict[str, dict[str, torch.Tensor]] | None = None,
    figures: bool = True,
) -> dict[str, dict]:
    """{start: metrics} of `policy` rolled out from every start (eval.horizon samples); logged
    against env step `step` (scalars, and the closed loop beside the nominal trajectory
    `nominal[start]`) unless `logger` is None; written to out/eval_<start>/ if `out` is given.
    `trajs`: that rollout already made ({start: single-copy trajectory}, a population's).
    `figures`: False skips this evaluation's closed-loop images (logger.figure_every)."""
    if trajs is None:
        horizon = int(cfg.eval.horizon)
        trajs = rollout_starts(loop, policy, starts, cfg.eval.xhat0, horizon, cfg.env)
    tol = make_tolerances(cfg.eval)
    results = {}
    for name, traj in trajs.items():
        m = start_metrics(loop, traj, tol)
        m["controller"] = "policy"
        results[name] = m
        if out is not None:
            write_evaluation(out / f"eval_{name}", traj, m)
        if logger is None:
            continue
        logger.scalars(
            {
                f"eval/{name}/rms_e1": m["rms_e"][0],
                f"eval/{name}/rms_track": m["rms_track"],
                f"eval/{name}/return": m["return"],
                f"eval/{name}/tv_u": m["tv_u"],
            },
            step,
        )
        if figures and logger.wants_figures:
            logger.figure(f"eval/{name}", closed_loop_figure(traj, nominal[name], name), step)
    return results
