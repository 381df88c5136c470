"""The training loop (paper Algorithm 1): collect → buffer → update → log → evaluate → checkpoint.

Every env sample adds B transitions and triggers `updates_per_step` DDPG updates. Episodes end
by truncation (horizon), the reward bound, or divergence; a finished episode is logged at once
and the env copy restarts (masked partial reset). Evaluation and checkpoints happen on episode
boundaries counted over all copies.
"""

from __future__ import annotations

import dataclasses
import random
import sys
import time
from pathlib import Path

import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf
from tensordict import TensorDictBase
from torchrl.envs import InitTracker, TransformedEnv
from torchrl.envs.utils import ExplorationType, set_exploration_type

from rlsmc.agent.factory import STORED_KEYS, build_agent
from rlsmc.agent.lr_schedule import decays, lr_factor
from rlsmc.agent.update import replay_update
from rlsmc.agent.weight_average import WeightAverage
from rlsmc.config.population import check_population
from rlsmc.config.schema import validate_config
from rlsmc.evaluation.policy_io import export_run_policy
from rlsmc.evaluation.rollout import Controller, make_tolerances, rollout_starts, zero_policy
from rlsmc.reporting.figures import write_figures
from rlsmc.reporting.plots import returns_figure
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
    record_budget,
    restore_average,
    restore_training,
    save_checkpoint,
    training_state,
)
from rlsmc.training.divergence import DivergenceWarnings
from rlsmc.training.env import make_env
from rlsmc.training.periodic_eval import eval_starts, evaluate_policy
from rlsmc.training.progress import Counters, LoopCpu, progress_bar, time_scalars
from rlsmc.training.selection import Selection


def train(cfg: DictConfig) -> dict:
    """Train DDPG on the coupled plants; returns (and writes) the final metrics. With
    trainer.population > 1: K agents in one process (rlsmc/training/population.py)."""
    if int(cfg.trainer.get("population", 1)) > 1:
        from rlsmc.training.population import PopulationTrainer

        return PopulationTrainer(cfg).run()
    return Trainer(cfg).run()


class Trainer:
    """One run: built from the config (or resumed from trainer.resume's checkpoint), then
    `run()`: collect → update → end of episode (log, evaluate, checkpoint) until
    trainer.episodes episodes have ended, and the final evaluation, exports and metrics."""

    def __init__(
        self, cfg: DictConfig, resumed_at: int | None = None, nominal_trajs: dict | None = None
    ) -> None:
        """`resumed_at`: a population's agent resumed by rlsmc/training/population.py (its env
        step: TensorBoard purges from there, the config text is not written again);
        `nominal_trajs`: the nominal law's trajectories from eval.starts rolled out elsewhere (a
        population's, for all its agents at once), else here."""
        self.t_start = time.perf_counter()
        validate_config(cfg)
        check_population(cfg)
        resume = load_checkpoint(cfg.trainer.resume) if cfg.trainer.resume else None
        if resume is not None:
            check_resumable(resume["config"], cfg)
            record_budget(cfg.trainer.resume, resume["config"], cfg)
        self.cfg = cfg
        self.keep_best = cfg.trainer.keep == "best"
        make_tolerances(cfg.eval)  # a bad tolerance fails before training, not at its end
        torch.set_num_threads(int(cfg.threads))
        _seed_everything(int(cfg.seed))
        self.device = _device(cfg.device)

        physics = make_physics(cfg)
        self.loop = make_loop(cfg, physics, compile=False)  # evaluation rollouts
        env_loop = make_loop(cfg, physics) if cfg.env.compile else self.loop
        self.env = TransformedEnv(make_env(cfg.env, env_loop, device=self.device), InitTracker())
        self.env.set_seed(int(cfg.seed))
        self.agent = build_agent(cfg, self.env, physics, self.device)
        self.eval_starts = eval_starts(cfg, self.loop.order)
        self.selection = Selection(cfg, self.loop)

        self.out = Path(cfg.trainer.resume) if resume is not None else Path(cfg.paths.output_dir)
        self.counters = Counters()
        self.best: dict[str, dict] = {}  # the actor weights that scored counters.best_rms_e1
        self.carrier = self.env.reset()  # what the next env step starts from
        if resume is not None:
            self.carrier = restore_training(
                resume, self.agent, self.env, self.counters, cfg.trainer.resume
            )
            self.best.update(resume["best"])
            self.apply_lr_schedule()
        # trainer.policy_average > 0: the average of the actor's weights is what is evaluated,
        # selected and kept (rlsmc/agent/weight_average.py); training does not read it
        rate = float(cfg.trainer.policy_average)
        self.average = WeightAverage(self.agent.actor.module, rate) if rate > 0 else None
        if self.average is not None and resume is not None:
            restore_average(resume, self.average, cfg.trainer.resume)
        purge = self.counters.env_steps if resume else resumed_at
        self.logger = Logger(cfg.logger, self.out, purge_step=purge)
        if resume is None and resumed_at is None:
            self.logger.text("config", f"```yaml\n{OmegaConf.to_yaml(cfg)}\n```")
        self.nominal_trajs = nominal_trajs or rollout_starts(
            self.loop, zero_policy, self.eval_starts, cfg.eval.xhat0, int(cfg.eval.horizon), cfg.env
        )
        self.times = {"env": 0.0, "update": 0.0, "eval": 0.0}
        self.losses: list[dict[str, float]] = []  # the updates' since the last episode ended
        self.progress = progress_bar(cfg, self.counters.episodes)
        self.divergence = DivergenceWarnings(
            float(cfg.env.divergence_bound), lambda line: self.progress.write(line, sys.stderr)
        )

    # -- the loop -------------------------------------------------------------------------------
    def run(self) -> dict:
        """Train to trainer.episodes episodes, then finish(); the run's metrics."""
        self.t_wall0 = time.perf_counter() - self.counters.wall_time_s
        t_loop, self.loop_cpu = time.perf_counter(), LoopCpu(self.counters.loop_cpu_s)
        while not self.finished():
            step_td, stored = self.collect()
            self.update()
            for copy in step_td["next", "done"].reshape(-1).nonzero().reshape(-1).tolist():
                self.end_episode(step_td, copy, stored)
                if self.finished():
                    break  # the last episode: the final evaluation and checkpoint follow
                self.evaluate_periodically()
                self.checkpoint_periodically()
        self.progress.close()
        self.divergence.close(self.counters.diverged_episodes)
        loop_s = {"wall": time.perf_counter() - t_loop, **self.loop_cpu.seconds()}
        self.counters.loop_cpu_s = loop_s["cpu_total"]
        return self.finish(loop_s)

    def finished(self) -> bool:
        """trainer.episodes episodes have ended (over all env copies)."""
        return self.counters.episodes >= int(self.cfg.trainer.episodes)

    def collect(self) -> tuple[TensorDictBase, torch.Tensor]:
        """One env sample of the exploring policy: its B transitions into the replay buffer
        (those with a non-finite value left out); the step's tensordict and which were stored."""
        t0 = time.perf_counter()
        explore = self.agent.explore
        with torch.no_grad(), set_exploration_type(ExplorationType.RANDOM):
            td = explore(self.carrier)
        explore[-1].step(self.env.batch_size[0])  # OU annealing counter
        step_td, self.carrier = self.env.step_and_maybe_reset(td)
        transitions = step_td.select(*STORED_KEYS)
        stored = _finite_rows(transitions)
        if bool(stored.any()):
            self.agent.buffer.extend(transitions[stored].cpu())
        self.counters.env_steps += self.env.batch_size[0]
        self.times["env"] += time.perf_counter() - t0
        return step_td, stored

    def update(self) -> None:
        """trainer.updates_per_step updates, once the buffer holds trainer.warmup_steps."""
        t0 = time.perf_counter()
        if len(self.agent.buffer) >= int(self.cfg.trainer.warmup_steps):
            for _ in range(int(self.cfg.trainer.updates_per_step)):
                self.losses.append(
                    replay_update(self.agent.updater, self.agent.buffer, self.counters, self.device)
                )
                if self.average is not None:
                    self.average.update()
        self.times["update"] += time.perf_counter() - t0

    def end_episode(self, step_td: TensorDictBase, copy: int, stored: torch.Tensor) -> None:
        """Env copy `copy`'s episode ended at this step: count it, announce a divergence and log
        the episode (return, length, counts, the mean losses since the last one, timings)."""
        c, done = self.counters, step_td["next"]
        c.episodes += 1
        ep_return = float(done["episode_return"][copy])
        diverged = bool(done["diverged"][copy])
        length = int(done["step_count"][copy])
        c.returns.append(ep_return)
        c.diverged_episodes += int(diverged)
        if diverged:
            finite_action = bool(torch.isfinite(step_td["action"][copy]).all())
            self.divergence.episode(c.episodes, copy, length, finite_action, bool(stored[copy]))
        scalars = {
            "train/episode_return": ep_return,
            "train/episode_length": length,
            "train/diverged_episodes": c.diverged_episodes,
            "train/skipped_updates": c.skipped_updates,
        }
        for key in ("loss_actor", "loss_value"):
            kept = [d[key] for d in self.losses if key in d]  # TD3: the actor's every d-th update
            if kept:
                scalars[f"train/{key}"] = float(np.mean(kept))
        self.losses.clear()
        if decays(self.cfg.optim):
            self.apply_lr_schedule()
            scalars["train/lr_factor"] = self.lr_scale()
        elapsed = time.perf_counter() - self.t_wall0
        scalars.update(time_scalars(self.times, c, elapsed))
        self.logger.scalars(scalars, c.env_steps)
        self.progress.update(1)
        self.progress.set_postfix(ret=f"{ep_return:.3g}")

    def lr_scale(self) -> float:
        """The learning rates' multiplier after the episodes ended so far (optim.lr_decay_*)."""
        o = self.cfg.optim
        total = int(self.cfg.trainer.episodes)
        return lr_factor(
            self.counters.episodes, total, float(o.lr_decay_from), float(o.lr_decay_to)
        )

    def scheduled_rates(self) -> tuple[float, float]:
        """(actor, critic) learning rates now: the configured ones times lr_scale()."""
        o, scale = self.cfg.optim, self.lr_scale()
        return float(o.actor_lr) * scale, float(o.critic_lr) * scale

    def apply_lr_schedule(self) -> None:
        """Both optimizers at scheduled_rates() (untouched without a decay, so the default run
        stays bit for bit what it was)."""
        if not decays(self.cfg.optim):
            return
        up = self.agent.updater
        for opt, lr in zip((up.opt_actor, up.opt_critic), self.scheduled_rates(), strict=True):
            for group in opt.param_groups:
                group["lr"] = lr

    def evaluate_periodically(self) -> None:
        every = int(self.cfg.trainer.eval_every)
        if every and self.counters.episodes % every == 0:
            t0 = time.perf_counter()
            self.evaluate()
            self.times["eval"] += time.perf_counter() - t0

    def checkpoint_periodically(self) -> None:
        every = int(self.cfg.trainer.checkpoint_every)
        if every and self.counters.episodes % every == 0:
            self.counters.wall_time_s = time.perf_counter() - self.t_wall0
            self.counters.loop_cpu_s = self.loop_cpu.total()
            self.checkpoint()

    # -- evaluation, checkpoint, the end --------------------------------------------------------
    @property
    def evaluated(self) -> torch.nn.Module:
        """The actor network that is evaluated and kept: the average of the weights
        (trainer.policy_average), else the trained one."""
        return self.agent.actor.module if self.average is None else self.average.module

    def policy(self, obs: torch.Tensor) -> torch.Tensor:
        """The deterministic evaluated actor, CPU tensors in and out."""
        return self.evaluated(obs.to(self.device)).reshape(-1).cpu()

    def evaluate(
        self, out_dir: Path | None = None, log: bool = True, rollouts: tuple | None = None
    ) -> dict:
        """The policy from every eval start (rlsmc/training/periodic_eval.py); notes the first
        episode reaching trainer.threshold_rms_e1 and keeps the best actor: by RMS e1 from the
        training start, or with trainer.selection_suite by that suite's trainer.selection_key.
        `rollouts`: (start trajectories, selection-suite trajectory or None) of this policy
        already rolled out (a population's batched evaluation), else rolled out here."""
        c = self.counters
        starts_trajs, suite_traj = rollouts if rollouts is not None else (None, None)
        logger = self.logger if log else None
        results = evaluate_policy(
            self.cfg,
            self.loop,
            self.policy,
            self.eval_starts,
            self.nominal_trajs,
            logger,
            c.env_steps,
            out=out_dir,
            trajs=starts_trajs,
            figures=self.figures_due(),
        )
        rms = results["train_start"]["rms_e"][0]
        if c.episodes_to_threshold is None and rms <= float(self.cfg.trainer.threshold_rms_e1):
            c.episodes_to_threshold = c.episodes
        if self.selection.improved(rms, c, self.policy, logger, c.env_steps, suite_traj):
            c.best_episode = c.episodes
            weights = self.evaluated.state_dict()
            self.best["actor"] = {k: v.detach().clone() for k, v in weights.items()}
        return results

    def figures_due(self) -> bool:
        """Whether this evaluation draws its closed-loop images: logger.figure_every = N draws
        them at the evaluations after multiples of N × trainer.eval_every episodes and at the
        run's end (N = 1: at every one). A function of the episodes ended: a resumed run draws
        where its uninterrupted twin does."""
        every, n = int(self.cfg.logger.figure_every), int(self.cfg.trainer.eval_every)
        episodes = self.counters.episodes
        if every == 1 or n == 0 or episodes >= int(self.cfg.trainer.episodes):
            return True
        return episodes % (n * every) == 0

    def evaluate_last(self, rollouts: tuple | None = None) -> dict:
        """The final evaluation of the last policy (written to the run dir unless keep=best);
        like every evaluation it may become the best (`rollouts` as in `evaluate`)."""
        return self.evaluate(out_dir=None if self.keep_best else self.out, rollouts=rollouts)

    def checkpoint(self) -> None:
        state = training_state(
            self.cfg, self.agent, self.env, self.carrier, self.counters, self.best, self.average
        )
        save_checkpoint(self.out, state)

    def finish(self, loop_s: dict[str, float], rollouts: FinalRollouts | None = None) -> dict:
        """Final deterministic evaluation (of the last policy, or of the best evaluated one when
        trainer.keep=best), the report suites, exports and the run's metrics. `rollouts`: those
        evaluations' rollouts made elsewhere (a population's, for all its agents at once)."""
        cfg, c, out, actor = self.cfg, self.counters, self.out, self.agent.actor
        r = rollouts or FinalRollouts()
        final = r.last if r.last is not None else self.evaluate_last()
        if cfg.trainer.checkpoint_every:  # the last policy's: training on goes on from it
            c.wall_time_s = time.perf_counter() - self.t_wall0
            self.checkpoint()
        if self.average is not None:  # the averaged weights are the run's policy from here
            actor.module.load_state_dict(self.average.state_dict())
            self.average = None
        if self.keep_best and "actor" in self.best:
            actor.module.load_state_dict(self.best["actor"])
            final = self.evaluate(out_dir=out, log=False, rollouts=r.kept)
        if self.selection.active:  # once, after selection: the kept policy
            final["suites"] = self.selection.report(self.policy, out, r.reports, r.evaluators)
        c.wall_time_s = time.perf_counter() - self.t_wall0
        export_run_policy(out, actor, self.env, cfg, self.loop.order)
        if cfg.figures.write:
            controller = Controller("policy", "nominal", self.policy)
            write_figures(cfg, controller, out / "figures", c.returns, self.logger, c.env_steps)
        if self.logger.wants_figures:
            self.logger.figure("train/returns", returns_figure([c.returns]), c.env_steps)
        metrics = {
            "final": final,
            "episodes_to_threshold": c.episodes_to_threshold,
            "policy_kept": cfg.trainer.keep,
            # the kept evaluation's episode; the last one's when none was kept (trainer.select_from)
            "policy_episode": c.best_episode
            if self.keep_best and "actor" in self.best
            else c.episodes,
            "threshold_rms_e1": float(cfg.trainer.threshold_rms_e1),
            "episodes": c.episodes,
            "env_steps": c.env_steps,
            "updates": c.updates,
            "skipped_updates": c.skipped_updates,
            "diverged_episodes": c.diverged_episodes,
            "episode_returns": c.returns,
            "wall_time_s": c.wall_time_s,
            "process_wall_s": time.perf_counter() - self.t_start,  # setup, loop, final eval
            "time_split_s": self.times,
            # this process's training loop (a resumed run: since resuming); cpu_total: with the
            # segments before (up to the checkpoint it resumed from)
            "loop_time_s": loop_s,
            "seed": int(cfg.seed),
            "machine": machine_info(int(cfg.threads)),
        }
        write_json(out / "metrics.json", metrics)
        self.logger.hparams(run_hparams(cfg, job_overrides()), hparam_metrics(metrics))
        self.logger.close()
        return metrics


@dataclasses.dataclass
class FinalRollouts:
    """What Trainer.finish would otherwise make itself (None: made by finish): the last
    policy's final evaluation (evaluate_last's results), the kept one's rollouts (Trainer.
    evaluate's `rollouts`), the report suites' trajectories of the kept one and their
    evaluators (Selection.report's `trajs`, `evaluators`)."""

    last: dict | None = None
    kept: tuple | None = None
    reports: dict | None = None
    evaluators: dict | None = None


# -- helpers ------------------------------------------------------------------------------------
def _device(name: str) -> torch.device:
    if name.startswith("cuda") and not torch.cuda.is_available():
        raise ConfigError(f"device={name!r}: CUDA is not available on this machine")
    return torch.device(name)


def _seed_everything(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)


def _finite_rows(td: TensorDictBase) -> torch.Tensor:
    ok = torch.ones(td.batch_size, dtype=torch.bool, device=td.device)
    for value in td.values(True, True):
        if value.is_floating_point():
            ok &= torch.isfinite(value).reshape(*td.batch_size, -1).all(-1)
    return ok
