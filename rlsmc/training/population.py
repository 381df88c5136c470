"""A population: K independent DDPG or TD3 agents trained in one process (trainer.population=K).

Agent k is set up exactly as the single run of its own config (rlsmc/training/population_config
.py: its seed, per-agent values and run dir <run dir>/agent_<k>/): an `AgentRun` (the Trainer)
builds its networks, logger, evaluation and selection. The population then batches what costs
per call: the K actors and critics stacked (rlsmc/agent/ensemble.py), one env of K·B copies,
per-agent replay (own rows, own sampling generator), per-agent OU noise (the generator the
single run's loop would draw from), one batched update of the K losses summed with per-agent
Adam, clipping and soft target updates (rlsmc/agent/population_update.py). Episode ends,
evaluations, best-policy selection, divergence and the final exports are each agent's own,
through its AgentRun, with its weights copied in from the population first; the periodic
evaluations' rollouts are one batched rollout of all agents (rlsmc/training/population_eval.py).

A checkpoint (population.pt in the run dir) holds the population's whole state; trainer.resume
=<run dir> continues it exactly.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from copy import deepcopy
from pathlib import Path

import torch
from omegaconf import DictConfig
from tensordict import TensorDictBase
from torchrl.envs import InitTracker, TransformedEnv

from rlsmc.agent.ensemble import agent_state, stack_networks
from rlsmc.agent.lr_schedule import decays
from rlsmc.agent.population_noise import PopulationOU
from rlsmc.agent.population_replay import FIELDS, PopulationReplay
from rlsmc.agent.population_td3 import (
    TargetSmoothing,
    TwinCritics,
    loss_critics,
    write_loss_critics,
)
from rlsmc.agent.population_update import PopulationUpdater
from rlsmc.agent.weight_average import WeightAverage
from rlsmc.config.population import check_population, population_size
from rlsmc.config.schema import validate_config
from rlsmc.reporting.runs import POPULATION as MARKER  # report.py skips the dir
from rlsmc.runtime.io import write_json
from rlsmc.sim.physics import make_loop, make_physics
from rlsmc.training.checkpoint import record_budget
from rlsmc.training.env import make_env
from rlsmc.training.population_checkpoint import (
    load_population,
    population_state,
    restore_population,
    save_population,
)
from rlsmc.training.population_config import agent_configs, write_agent_dir
from rlsmc.training.population_eval import PopulationEvaluation, Rollouts, nominal_rollouts
from rlsmc.training.progress import LoopCpu
from rlsmc.training.trainer import FinalRollouts, Trainer


class AgentRun(Trainer):
    """One agent of a population: a Trainer whose checkpoint is the population's, and whose
    periodic evaluations take their rollouts from the population's batched one (`prefetch`)."""

    prefetch: Callable[[], Rollouts] | None = None

    def checkpoint(self) -> None:
        pass  # the population's checkpoint holds this agent (population.pt in the run dir)

    def evaluate(self, out_dir=None, log: bool = True, rollouts: Rollouts | None = None) -> dict:
        if rollouts is None and self.prefetch is not None:
            rollouts = self.prefetch()
        return super().evaluate(out_dir, log, rollouts)


class PopulationTrainer:
    def __init__(self, cfg: DictConfig) -> None:
        validate_config(cfg)
        check_population(cfg)
        self.cfg, K = cfg, population_size(cfg)
        resume = load_population(cfg.trainer.resume, cfg) if cfg.trainer.resume else None
        self.out = Path(cfg.trainer.resume) if resume is not None else Path(cfg.paths.output_dir)
        if resume is not None:
            record_budget(self.out, resume["config"], cfg)
        self.device = torch.device(cfg.device)
        configs = agent_configs(cfg, self.out)
        nominal = nominal_rollouts(cfg, configs)  # every agent's, one rollout
        self.agents: list[AgentRun] = []
        noise_states = []
        for k, acfg in enumerate(configs):
            if resume is None:
                write_agent_dir(self.out, cfg, acfg, k)
            else:  # a budget extended on resume, recorded where each agent's run is read
                record_budget(acfg.paths.output_dir, resume["config"], cfg)
            at = resume["agents"][k]["counters"]["env_steps"] if resume is not None else None
            self.agents.append(AgentRun(acfg, resumed_at=at, nominal_trajs=nominal[k]))
            # where the single run's loop would start drawing its OU noise
            noise_states.append(torch.get_rng_state())
        self.K, self.B = K, int(cfg.env.batch_size)
        self.td3 = cfg.loss.name == "td3"
        self.actor = stack_networks([a.agent.actor.module for a in self.agents])
        per = [a.cfg for a in self.agents]
        ex = cfg.exploration
        self.noise = PopulationOU(
            noise_states,
            [float(c.exploration.sigma) for c in per],
            [float(c.exploration.theta) for c in per],
            ex.dt,
            ex.eps_init,
            ex.eps_end,
            ex.annealing_steps,
            (K, self.B),
            self.device,
        )
        td3: dict = {}
        if self.td3:  # each agent's twin critics, TD3Loss's own (population_td3.py)
            copies = int(cfg.loss.num_qvalue_nets)
            nets = [
                n for a in self.agents for n in loss_critics(a.agent.loss, a.agent.critic.module)
            ]
            self.critic = TwinCritics(stack_networks(nets), copies)
            smoothing = TargetSmoothing(
                self.noise.generators, cfg.loss.policy_noise, cfg.loss.noise_clip
            )
            td3 = {"policy_delay": cfg.loss.policy_delay, "smoothing": smoothing}
        else:
            self.critic = stack_networks([a.agent.critic.module for a in self.agents])
        self.updater = PopulationUpdater(
            self.actor,
            self.critic,
            gamma=[float(c.loss.gamma) for c in per],
            loss_function=cfg.loss.loss_function,
            terminated_key="terminated" if cfg.loss.bootstrap_on_truncation else "done",
            actor_lr=[float(c.optim.actor_lr) for c in per],
            critic_lr=[float(c.optim.critic_lr) for c in per],
            tau=[float(c.optim.tau) for c in per],
            weight_decay=float(cfg.optim.weight_decay),
            grad_clip=cfg.optim.grad_clip,
            fused=bool(cfg.optim.fused),
            **td3,
        )
        # after the updater, whose flat parameters the stacked actor's are views of
        rate = float(cfg.trainer.policy_average)  # one rate for all agents
        self.average = WeightAverage(self.actor, rate) if rate > 0 else None
        # the stacked actor that is evaluated and kept (Trainer.evaluated)
        self.evaluated = self.actor if self.average is None else self.average.module
        self.evaluation = PopulationEvaluation(self.agents, self.evaluated, self.device)
        seeds = [int(c.seed) for c in per]
        self.replay = PopulationReplay(
            cfg.buffer.capacity, cfg.buffer.batch_size, seeds, self.device
        )
        self.env = self._make_env(per)
        self.carrier = self.env.reset()
        if resume is not None:
            self.carrier = restore_population(resume, self)
            for k in range(K):
                self.apply_lr_schedule(k)
        self.times = {"env": 0.0, "update": 0.0, "eval": 0.0}
        write_json(self.out / MARKER, self.summary())

    def summary(self) -> dict:
        """population.json: the population's agents (report.py reads their dirs, not this one)."""
        return {
            "population": self.K,
            "agents": [str(Path(a.out).relative_to(self.out)) for a in self.agents],
            "seeds": [int(a.cfg.seed) for a in self.agents],
        }

    def _make_env(self, per: list[DictConfig]) -> TransformedEnv:
        """One env of K·B copies (agent k's are k·B … k·B + B − 1), each with its agent's q_u."""
        cfg = self.cfg
        physics = make_physics(cfg)
        loop = make_loop(cfg, physics, compile=bool(cfg.env.compile))
        env_cfg = cfg.env.copy()
        env_cfg.batch_size = self.K * self.B
        base = make_env(env_cfg, loop, device=self.device)
        q_u = torch.tensor([float(c.env.q_u) for c in per], dtype=loop.dtype)
        base.rules = dataclasses.replace(base.rules, q_u=q_u.repeat_interleave(self.B))
        env = TransformedEnv(base, InitTracker())
        env.set_seed(int(cfg.seed))
        base.set_group_seeds([int(c.seed) for c in per])  # each agent's draws: its single run's
        return env

    # -- the loop -------------------------------------------------------------------------------
    def run(self) -> dict:
        t0 = time.perf_counter()
        wall0 = t0 - self.agents[0].counters.wall_time_s
        for a in self.agents:
            a.t_wall0, a.times = wall0, self.times
        self.loop_cpu = LoopCpu(self.agents[0].counters.loop_cpu_s)
        while not all(a.finished() for a in self.agents):
            active = [not a.finished() for a in self.agents]
            step_td = self.collect(active)
            self.update(active)
            self.end_episodes(step_td, active)
        loop_s = {"wall": time.perf_counter() - t0, **self.loop_cpu.seconds()}
        for a in self.agents:
            a.counters.loop_cpu_s = loop_s["cpu_total"]
        metrics = []
        finals = self.final_evaluations()
        for k, a in enumerate(self.agents):
            self.sync(k)
            a.progress.close()
            a.divergence.close(a.counters.diverged_episodes)
            metrics.append(a.finish(loop_s, finals[k]))
        if self.cfg.trainer.checkpoint_every:
            self.checkpoint()
        summary = {**self.summary(), "loop_time_s": loop_s, "time_split_s": self.times}
        write_json(self.out / MARKER, summary)
        rms = [m["final"]["train_start"]["rms_e"][0] for m in metrics]
        return {"final": {"train_start": {"rms_e": [sum(rms) / len(rms)]}}, "agents": metrics}

    def collect(self, active: list[bool]) -> TensorDictBase:
        """One env sample of the K exploring policies; each active agent's finite transitions
        into its replay."""
        t0 = time.perf_counter()
        K, B, td = self.K, self.B, self.carrier
        with torch.no_grad():
            action = self.actor(td["observation"].reshape(K, B, -1))
            action = self.noise(action, td["is_init"].reshape(K, B))
        self.noise.anneal(B)
        td.set("action", action.reshape(K * B, -1))
        step_td, self.carrier = self.env.step_and_maybe_reset(td)
        rows = {key: step_td.get(src).reshape(K, B, -1) for key, src in FIELDS.items()}
        stored = torch.tensor(active, device=action.device).unsqueeze(1).expand(K, B).clone()
        for value in rows.values():
            if value.is_floating_point():
                stored &= torch.isfinite(value).all(-1)
        self.replay.extend(rows, stored)
        self._stored = stored.cpu()
        for k, a in enumerate(self.agents):
            if active[k]:
                a.counters.env_steps += B
        self.times["env"] += time.perf_counter() - t0
        return step_td

    def update(self, active: list[bool]) -> None:
        """trainer.updates_per_step updates of every active agent whose replay holds
        trainer.warmup_steps transitions."""
        t0 = time.perf_counter()
        warmup = int(self.cfg.trainer.warmup_steps)
        lengths = self.replay.lengths.tolist()
        warm = [on and n >= warmup for on, n in zip(active, lengths, strict=True)]
        if any(warm):
            mask = torch.tensor(warm, device=self.device)
            for _ in range(int(self.cfg.trainer.updates_per_step)):
                done = [a.counters.updates for a in self.agents]
                out = self.updater(self.replay.sample(warm), mask, done)
                if self.average is not None:
                    self.average.update(mask)
                la, lv, up, with_actor = (t.tolist() for t in out)
                for k, a in enumerate(self.agents):
                    if not warm[k]:
                        continue
                    if up[k]:
                        a.counters.updates += 1
                        actor = {"loss_actor": la[k]} if with_actor[k] else {}
                        a.losses.append({**actor, "loss_value": lv[k]})
                    else:
                        a.counters.skipped_updates += 1
                        a.losses.append({})
        self.times["update"] += time.perf_counter() - t0

    def end_episodes(self, step_td: TensorDictBase, active: list[bool]) -> None:
        """Each active agent's ended episodes, as its single run ends them (log, evaluate);
        then the population's checkpoint if an agent reached a checkpoint boundary."""
        K, B = self.K, self.B
        done = step_td["next", "done"].reshape(K, B)
        due = False
        every = int(self.cfg.trainer.checkpoint_every)
        batched: list[Rollouts] = []  # the weights hold still here: one rollout serves them all

        def rollouts(k: int) -> Rollouts:
            if not batched:
                batched.extend(self.evaluation())
            return batched[k]

        for k in (k for k in range(K) if active[k] and bool(done[k].any())):
            a, agent_td = self.agents[k], step_td.reshape(K, B)[k]
            self.sync(k)
            a.prefetch = lambda k=k: rollouts(k)
            for copy in done[k].nonzero().reshape(-1).tolist():
                a.end_episode(agent_td, copy, self._stored[k])
                self.apply_lr_schedule(k)
                if a.finished():
                    break
                a.evaluate_periodically()  # its time counts in the shared times["eval"]
                due |= bool(every) and a.counters.episodes % every == 0
            a.prefetch = None
        if due:
            cpu = self.loop_cpu.total()
            for a in self.agents:
                a.counters.loop_cpu_s = cpu
            self.checkpoint()

    def final_evaluations(self) -> list[FinalRollouts]:
        """Every agent's final evaluations with their rollouts made at once (Trainer.finish):
        its last policy's (the population's current weights: evaluated here, since it may
        become the best), then its kept policy's (trainer.keep=best: the best evaluated actor,
        when there is one) and the report suites' on the kept policy."""
        K, first = self.K, self.agents[0]
        last = []
        for k, (a, rollouts) in enumerate(zip(self.agents, self.evaluation(), strict=True)):
            self.sync(k)
            last.append(a.evaluate_last(rollouts))
        has_best = [a.keep_best and "actor" in a.best for a in self.agents]
        kept_modules = []
        for k, a in enumerate(self.agents):
            module = deepcopy(a.agent.actor.module)
            current = agent_state(self.evaluated, k)
            module.load_state_dict(a.best["actor"] if has_best[k] else current)
            kept_modules.append(module)
        kept_actor = stack_networks(kept_modules)
        kept = self.evaluation(kept_actor) if any(has_best) else [None] * K
        suites = first.selection.reported
        reports = self.evaluation.report_suites(suites, kept_actor) if suites else [None] * K
        evaluators = first.selection.report_evaluators() if suites else None  # shared: the
        # nominal law's results on a suite's cases do not depend on the agent
        return [
            FinalRollouts(last[k], kept[k] if has_best[k] else None, reports[k], evaluators)
            for k in range(K)
        ]

    def apply_lr_schedule(self, k: int) -> None:
        """Agent k's rows of the population's optimizers at its single run's rates (its own
        episodes and configured rates: Trainer.scheduled_rates)."""
        a = self.agents[k]
        if decays(a.cfg.optim):
            self.updater.opt_actor.lr[k], self.updater.opt_critic.lr[k] = a.scheduled_rates()

    # -- agents' weights, checkpoint ------------------------------------------------------------
    def sync(self, k: int) -> None:
        """Agent k's actor and critic weights into its AgentRun's (single-run) modules."""
        run = self.agents[k]
        a = run.agent
        a.actor.module.load_state_dict(agent_state(self.actor, k))
        if run.average is not None:
            run.average.load_state_dict(agent_state(self.evaluated, k))
        if not self.td3:
            a.critic.module.load_state_dict(agent_state(self.critic, k))
            return
        copies = self.critic.copies  # TD3: the loss's critics and targets are the trained ones
        rows = range(k * copies, (k + 1) * copies)
        for net, target in ((self.critic, False), (self.updater.target_critic, True)):
            write_loss_critics(a.loss, [agent_state(net.stacked, r) for r in rows], target)

    def checkpoint(self) -> None:
        elapsed = time.perf_counter() - self.agents[0].t_wall0
        for a in self.agents:
            a.counters.wall_time_s = elapsed
        save_population(self.out, population_state(self))
