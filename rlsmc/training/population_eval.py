"""A population's periodic evaluation as ONE batched rollout: every agent's deterministic policy
from its eval starts and over its selection suite's cases (issue 15, item 4).

A single run rolls its policy out twice per evaluation (eval.starts, then the selection suite),
and a population of K agents would do that K times: the per-sample cost of a rollout hardly
depends on its width, so the K agents × (starts + suite cases) copies go in one rollout of the
stacked actor. Copy (k, j) is case j of agent k: the eval starts with the run's truth and
reference (x̂0 = eval.xhat0 or x0), then the selection suite's cases with their own, and the
reward charges agent k's q_u. Each agent's slice is what its own two rollouts give (to float
rounding: the stacked actor's batched matmuls; tests/test_population_eval.py), and goes through
its own metrics, logging and selection (Trainer.evaluate's `rollouts`).
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import Tensor, nn

from rlsmc.dynamics.reference import batch_references
from rlsmc.evaluation.rollout import rollout
from rlsmc.evaluation.suite_eval import SuiteEvaluator
from rlsmc.sim.coupled import CoupledPlants
from rlsmc.sim.physics import make_loop, make_physics

Rollouts = tuple[dict[str, dict[str, Tensor]], dict[str, Tensor] | None]


class PopulationEvaluation:
    """The K agents' periodic rollouts at once; `agents` are the population's AgentRuns (the
    same plant, eval starts, horizon, features and selection suite: only q_u may differ)."""

    def __init__(self, agents: Sequence, actor: nn.Module, device: torch.device) -> None:
        first = agents[0]
        cfg = first.cfg
        # eval.compile: the same plants and laws with the sample compiled (rlsmc/sim/coupled.py)
        compiled = bool(cfg.eval.get("compile", False))
        self.loop: CoupledPlants = (
            make_loop(cfg, make_physics(cfg), compile=True) if compiled else first.loop
        )
        self.actor, self.device, self.K = actor, device, len(agents)
        self.horizon, self.env_cfg = int(cfg.eval.horizon), cfg.env
        self.starts = list(first.eval_starts)
        x0 = [list(map(float, v)) for v in first.eval_starts.values()]
        xhat0 = (
            [list(v) for v in x0]
            if cfg.eval.xhat0 is None
            else [list(map(float, cfg.eval.xhat0))] * len(x0)
        )
        truths = [self.loop.true] * len(x0)
        refs = [self.loop.smc.reference] * len(x0)
        self.suite: SuiteEvaluator | None = first.selection.evaluator
        if self.suite is not None:
            cases = self.suite.suite.cases
            x0 += [list(c.x0) for c in cases]
            xhat0 += [list(c.xhat0) for c in cases]
            truths += [c.true for c in cases]
            refs += [c.reference for c in cases]
        self.C = len(x0)  # copies per agent
        dtype, K = self.loop.dtype, self.K
        self.x0 = torch.tensor(x0 * K, dtype=dtype)
        self.xhat0 = torch.tensor(xhat0 * K, dtype=dtype)
        self.stacked = self.loop.with_truths(truths * K)
        self.reference = batch_references(refs * K, dtype)
        q_u = torch.tensor([float(a.cfg.env.q_u) for a in agents], dtype=dtype)
        self.q_u = q_u.repeat_interleave(self.C)

    def policy(self, obs: Tensor) -> Tensor:
        """The K deterministic actors on their own copies: [K·C, obs] -> [K·C]."""
        out = self.actor(obs.to(self.device).reshape(self.K, self.C, -1))
        return out.reshape(-1).cpu()

    def __call__(self) -> list[Rollouts]:
        """Agent k's (start trajectories, selection-suite trajectory or None), for every k."""
        env = self.env_cfg
        traj = rollout(
            self.loop,
            self.policy,
            self.x0,
            self.xhat0,
            self.horizon,
            env.features,
            env.q,
            self.q_u,
            float(env.get("divergence_bound", 1e3)),
            stacked=self.stacked,
            reference=self.reference,
        )
        out, S = [], len(self.starts)
        for k in range(self.K):
            base = k * self.C
            starts = {
                name: {key: v[base + i : base + i + 1] for key, v in traj.items()}
                for i, name in enumerate(self.starts)
            }
            suite = None
            if self.suite is not None:
                suite = {key: v[base + S : base + self.C] for key, v in traj.items()}
            out.append((starts, suite))
        return out
