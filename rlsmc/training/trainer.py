"""The training loop (paper Algorithm 1): collect → buffer → update → log → evaluate → checkpoint.

Every env sample adds B transitions and triggers `updates_per_step` DDPG updates. Episodes end
by truncation (horizon), the reward bound, or divergence; a finished episode is logged at once
and the env copy restarts (masked partial reset). Evaluation and checkpoints happen on episode
boundaries counted over all copies.
"""

from __future__ import annotations

import dataclasses
import random
import time
from pathlib import Path

import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf
from tensordict import TensorDictBase
from torchrl.envs import InitTracker, TransformedEnv
from torchrl.envs.utils import ExplorationType, set_exploration_type

from rlsmc.agent.factory import STORED_KEYS, build_agent
from rlsmc.config.schema import validate_config
from rlsmc.evaluation.policy_io import export_run_policy
from rlsmc.evaluation.rollout import (
    Controller,
    make_tolerances,
    rollout_starts,
    start_metrics,
    write_evaluation,
    zero_policy,
)
from rlsmc.reporting.figures import write_figures
from rlsmc.reporting.plots import closed_loop_figure, returns_figure
from rlsmc.runtime.errors import ConfigError
from rlsmc.runtime.hparams import hparam_metrics, run_hparams
from rlsmc.runtime.io import write_json
from rlsmc.runtime.logger import Logger
from rlsmc.runtime.machine import machine_info
from rlsmc.runtime.provenance import job_overrides
from rlsmc.sim.physics import make_loop, make_physics
from rlsmc.training.checkpoint import (
    check_resumable,
    load_checkpoint,
    restore_training,
    save_checkpoint,
    training_state,
)
from rlsmc.training.env import make_env


@dataclasses.dataclass
class Counters:
    episodes: int = 0
    env_steps: int = 0
    updates: int = 0
    skipped_updates: int = 0
    diverged_episodes: int = 0
    episodes_to_threshold: int | None = None
    best_rms_e1: float = float("inf")  # best deterministic RMS e1 from the training start
    best_episode: int | None = None
    wall_time_s: float = 0.0
    returns: list[float] = dataclasses.field(default_factory=list)


def train(cfg: DictConfig) -> dict:
    """Train DDPG on the coupled plants; returns (and writes) the final metrics."""
    t_start = time.perf_counter()
    validate_config(cfg)
    resume = load_checkpoint(cfg.trainer.resume) if cfg.trainer.resume else None
    if resume is not None:
        check_resumable(resume["config"], cfg)
    keep_best = cfg.trainer.keep == "best"
    make_tolerances(cfg.eval)  # a bad tolerance fails before training, not at its end
    torch.set_num_threads(int(cfg.threads))
    _seed_everything(int(cfg.seed))
    device = _device(cfg.device)

    physics = make_physics(cfg)
    loop = make_loop(cfg, physics, compile=False)  # evaluation rollouts
    env_loop = make_loop(cfg, physics) if cfg.env.compile else loop
    env = TransformedEnv(make_env(cfg.env, env_loop, device=device), InitTracker())
    env.set_seed(int(cfg.seed))
    agent = build_agent(cfg, env, physics, device)
    actor, explore, buffer = agent.actor, agent.explore, agent.buffer
    eval_starts = _eval_starts(cfg, loop.order)

    out = Path(cfg.trainer.resume) if resume is not None else Path(cfg.paths.output_dir)
    counters = Counters()
    best: dict[str, dict] = {}  # the actor weights that scored counters.best_rms_e1
    td = env.reset()
    if resume is not None:
        td = restore_training(resume, agent, env, counters)
        best.update(resume["best"])
    logger = Logger(cfg.logger, out, purge_step=counters.env_steps if resume else None)
    if resume is None:
        logger.text("config", f"```yaml\n{OmegaConf.to_yaml(cfg)}\n```")

    def policy(obs: torch.Tensor) -> torch.Tensor:
        return actor.module(obs.to(device)).reshape(-1).cpu()

    def evaluate(out_dir: Path | None = None, log: bool = True) -> dict:
        results = _evaluate(
            cfg,
            loop,
            policy,
            eval_starts,
            nominal_trajs,
            counters,
            logger if log else None,
            out=out_dir,
        )
        rms = results["train_start"]["rms_e"][0]
        if rms < counters.best_rms_e1:  # NaN never wins
            counters.best_rms_e1, counters.best_episode = rms, counters.episodes
            best["actor"] = {k: v.detach().clone() for k, v in actor.module.state_dict().items()}
        return results

    nominal_trajs = rollout_starts(
        loop, zero_policy, eval_starts, cfg.eval.xhat0, int(cfg.eval.horizon), cfg.env
    )

    def update() -> dict[str, float]:
        result = agent.updater(buffer.sample().to(device), counters.updates)
        if result is None:
            counters.skipped_updates += 1
            return {}
        counters.updates += 1
        return result

    def checkpoint(carrier: TensorDictBase) -> None:
        save_checkpoint(out, training_state(cfg, agent, env, carrier, counters, best))

    progress = _progress(cfg, counters.episodes)
    times = {"env": 0.0, "update": 0.0, "eval": 0.0}
    losses: list[dict[str, float]] = []
    t_wall0 = time.perf_counter() - counters.wall_time_s
    t_loop, t_loop_cpu = time.perf_counter(), time.process_time()
    total_episodes = int(cfg.trainer.episodes)
    while counters.episodes < total_episodes:
        t0 = time.perf_counter()
        with torch.no_grad(), set_exploration_type(ExplorationType.RANDOM):
            td = explore(td)
        explore[-1].step(env.batch_size[0])  # OU annealing counter
        step_td, td = env.step_and_maybe_reset(td)
        transitions = step_td.select(*STORED_KEYS)
        finite = _finite_rows(transitions)
        if bool(finite.any()):
            buffer.extend(transitions[finite].cpu())
        counters.env_steps += env.batch_size[0]
        t1 = time.perf_counter()
        times["env"] += t1 - t0
        if len(buffer) >= int(cfg.trainer.warmup_steps):
            for _ in range(int(cfg.trainer.updates_per_step)):
                losses.append(update())
        times["update"] += time.perf_counter() - t1

        done = step_td["next", "done"].reshape(-1)
        for i in done.nonzero().reshape(-1).tolist():
            counters.episodes += 1
            ep_return = float(step_td["next", "episode_return"][i])
            diverged = bool(step_td["next", "diverged"][i])
            counters.returns.append(ep_return)
            counters.diverged_episodes += int(diverged)
            scalars = {
                "train/episode_return": ep_return,
                "train/episode_length": int(step_td["next", "step_count"][i]),
                "train/diverged_episodes": counters.diverged_episodes,
                "train/skipped_updates": counters.skipped_updates,
            }
            for key in ("loss_actor", "loss_value"):
                kept = [d[key] for d in losses if key in d]  # TD3: the actor's every d-th update
                if kept:
                    scalars[f"train/{key}"] = float(np.mean(kept))
            losses.clear()
            elapsed = time.perf_counter() - t_wall0
            scalars.update(_time_scalars(times, counters, elapsed))
            logger.scalars(scalars, counters.env_steps)
            progress.update(1)
            progress.set_postfix(ret=f"{ep_return:.3g}")

            if counters.episodes >= total_episodes:
                break
            every = int(cfg.trainer.eval_every)
            if every and counters.episodes % every == 0:
                t_eval = time.perf_counter()
                evaluate()
                times["eval"] += time.perf_counter() - t_eval
            every = int(cfg.trainer.checkpoint_every)
            if every and counters.episodes % every == 0:
                counters.wall_time_s = time.perf_counter() - t_wall0
                checkpoint(td)
    progress.close()
    loop_s = {"wall": time.perf_counter() - t_loop, "cpu": time.process_time() - t_loop_cpu}

    # Final deterministic evaluation (of the last policy, or of the best evaluated one when
    # trainer.keep=best: selected on the training start only), exports and the run's metrics.
    final = evaluate(out_dir=None if keep_best else out)
    if keep_best and "actor" in best:
        actor.module.load_state_dict(best["actor"])
        final = evaluate(out_dir=out, log=False)
    counters.wall_time_s = time.perf_counter() - t_wall0
    export_run_policy(out, actor, env, cfg, loop.order)
    if cfg.figures.write:
        controller = Controller("policy", "nominal", policy)
        write_figures(
            cfg, controller, out / "figures", counters.returns, logger, counters.env_steps
        )
    logger.figure("train/returns", returns_figure([counters.returns]), counters.env_steps)
    metrics = {
        "final": final,
        "episodes_to_threshold": counters.episodes_to_threshold,
        "policy_kept": cfg.trainer.keep,
        "policy_episode": counters.best_episode if keep_best else counters.episodes,
        "threshold_rms_e1": float(cfg.trainer.threshold_rms_e1),
        "episodes": counters.episodes,
        "env_steps": counters.env_steps,
        "updates": counters.updates,
        "skipped_updates": counters.skipped_updates,
        "diverged_episodes": counters.diverged_episodes,
        "episode_returns": counters.returns,
        "wall_time_s": counters.wall_time_s,
        "process_wall_s": time.perf_counter() - t_start,  # this call: setup, loop, final eval
        "time_split_s": times,
        "loop_time_s": loop_s,  # this process's training loop (a resumed run: since resuming)
        "seed": int(cfg.seed),
        "machine": machine_info(int(cfg.threads)),
    }
    write_json(out / "metrics.json", metrics)
    if cfg.trainer.checkpoint_every:
        checkpoint(td)
    logger.hparams(run_hparams(cfg, job_overrides()), hparam_metrics(metrics))
    logger.close()
    return metrics


# -- helpers ------------------------------------------------------------------------------------
def _device(name: str) -> torch.device:
    if name.startswith("cuda") and not torch.cuda.is_available():
        raise ConfigError(f"device={name!r}: CUDA is not available on this machine")
    return torch.device(name)


def _seed_everything(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)


def _eval_starts(cfg, order: int) -> dict[str, list[float]]:
    if cfg.eval.horizon < 1:
        raise ConfigError(f"eval.horizon={cfg.eval.horizon}: must be an integer >= 1")
    starts = {name: [float(v) for v in x0] for name, x0 in cfg.eval.starts.items()}
    if "train_start" not in starts:
        raise ConfigError("eval.starts.train_start: missing (the threshold is measured there)")
    for name, x0 in starts.items():
        if len(x0) != order:
            raise ConfigError(f"eval.starts.{name}={x0}: needs {order} values")
    return starts


def _evaluate(cfg, loop, policy, starts, nominal, counters, logger, out: Path | None = None):
    trajs = rollout_starts(loop, policy, starts, cfg.eval.xhat0, int(cfg.eval.horizon), cfg.env)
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
            counters.env_steps,
        )
        logger.figure(
            f"eval/{name}", closed_loop_figure(traj, nominal[name], name), counters.env_steps
        )
    rms = results["train_start"]["rms_e"][0]
    if counters.episodes_to_threshold is None and rms <= float(cfg.trainer.threshold_rms_e1):
        counters.episodes_to_threshold = counters.episodes
    return results


def _finite_rows(td: TensorDictBase) -> torch.Tensor:
    ok = torch.ones(td.batch_size, dtype=torch.bool, device=td.device)
    for value in td.values(True, True):
        if value.is_floating_point():
            ok &= torch.isfinite(value).reshape(*td.batch_size, -1).all(-1)
    return ok


def _time_scalars(times: dict[str, float], counters: Counters, elapsed: float) -> dict:
    total = max(elapsed, 1e-9)
    return {
        "time/env_steps_per_s": counters.env_steps / total,
        "time/updates_per_s": counters.updates / total,
        "time/share_update": times["update"] / total,
        "time/share_env": times["env"] / total,
        "time/share_eval": times["eval"] / total,
        "time/wall_s": elapsed,
    }


def _progress(cfg, initial: int):
    from tqdm import tqdm

    return tqdm(
        total=int(cfg.trainer.episodes),
        initial=initial,
        unit="ep",
        disable=not cfg.trainer.progress,
        dynamic_ncols=True,
    )
