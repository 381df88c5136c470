"""A population's rollouts batched over its agents (issue 15, item 4): every agent's deterministic
policy (or the nominal law alone) on every case in ONE rollout.

A single run rolls out per evaluation: the nominal trajectories from eval.starts once, then at
every periodic evaluation its policy from those starts and over the selection suite, and at the
end the kept policy again and over the report suites. The per-sample cost of a rollout hardly
depends on its width, so a population of K agents rolls the K agents × C cases out at once with
the stacked actor: copy (k, j) is case j of agent k, the reward charges agent k's q_u. Each
agent's slice is what its own rollout gives (to float rounding: the stacked actor's batched
matmuls; tests/test_population_eval.py), and goes through its own metrics, logging and
selection (Trainer.evaluate's `rollouts`, Selection.report's `trajs`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import torch
from torch import Tensor, nn

from rlsmc.dynamics.plants import NormalFormPlant
from rlsmc.dynamics.reference import Reference, batch_references
from rlsmc.evaluation.rollout import rollout, split_rows, zero_policy
from rlsmc.evaluation.suites import Suite
from rlsmc.sim.coupled import CoupledPlants
from rlsmc.sim.physics import make_loop, make_physics
from rlsmc.training.periodic_eval import eval_starts

Traj = dict[str, Tensor]
Rollouts = tuple[dict[str, Traj], Traj | None]  # (start trajectories, selection-suite trajectory)


class AgentsCases:
    """K agents × C cases as the tensors of one rollout. `truths`/`refs` None: the loop's own
    (configured) truth and reference for every copy, as a single run's start rollouts use."""

    def __init__(
        self,
        loop: CoupledPlants,
        K: int,
        x0: Sequence[Sequence[float]],
        xhat0: Sequence[Sequence[float]],
        truths: Sequence[NormalFormPlant] | None,
        refs: Sequence[Reference] | None,
        q_u: Sequence[float],
        parts: Sequence[int] | None = None,
    ) -> None:
        dtype = loop.dtype
        self.loop, self.K, self.C = loop, K, len(x0)
        self.x0 = torch.tensor([list(map(float, v)) for v in x0] * K, dtype=dtype)
        self.xhat0 = torch.tensor([list(map(float, v)) for v in xhat0] * K, dtype=dtype)
        self.stacked = None if truths is None else loop.with_truths(list(truths) * K)
        self.reference = None if refs is None else batch_references(list(refs) * K, dtype)
        self.q_u = torch.tensor(list(q_u), dtype=dtype).repeat_interleave(self.C)
        # the rollouts a single run would make of these cases, by size: measurement noise is
        # drawn per part and agent from its own generator, as each of those rollouts draws it
        self.noise_groups = list(parts or [self.C]) * K
        assert sum(self.noise_groups) == K * self.C

    def __call__(self, policy: Callable[[Tensor], Tensor], horizon: int, env_cfg) -> list[Traj]:
        """The rollout of `policy` on every copy ([K·C, obs] -> [K·C]); agent k's [C, …] slices."""
        traj = rollout(
            self.loop,
            policy,
            self.x0,
            self.xhat0,
            horizon,
            env_cfg.features,
            env_cfg.q,
            self.q_u,
            float(env_cfg.divergence_bound),
            stacked=self.stacked,
            reference=self.reference,
            noise_groups=self.noise_groups,
            error_power=float(env_cfg.error_power),
        )
        return split_rows(traj, [self.C] * self.K)


def stacked_policy(actor: nn.Module, K: int, C: int, device: torch.device) -> Callable:
    """The K deterministic actors of a stacked `actor`, each on its own C copies."""

    def policy(obs: Tensor) -> Tensor:
        return actor(obs.to(device).reshape(K, C, -1)).reshape(-1).cpu()

    return policy


def _starts(cfg, order: int) -> tuple[list[str], list[list[float]], list[list[float]]]:
    """eval.starts' names, x0 and x̂0 (eval.xhat0, or x0), as rollout_starts takes them."""
    starts = eval_starts(cfg, order)
    x0 = list(starts.values())
    xhat0 = x0 if cfg.eval.xhat0 is None else [list(map(float, cfg.eval.xhat0))] * len(x0)
    return list(starts), x0, xhat0


def _per_start(names: list[str], traj: Traj) -> dict[str, Traj]:
    return dict(zip(names, split_rows(traj, [1] * len(names)), strict=True))


def nominal_rollouts(cfg, configs: Sequence) -> list[dict[str, Traj]]:
    """Every agent's nominal trajectories from eval.starts (Trainer.nominal_trajs: the nominal
    law alone, u1 = 0) in one rollout; `configs` the agents' configs (their q_u)."""
    loop = make_loop(cfg, make_physics(cfg), compile=False)
    names, x0, xhat0 = _starts(cfg, loop.order)
    q_u = [float(c.env.q_u) for c in configs]
    cases = AgentsCases(loop, len(configs), x0, xhat0, None, None, q_u)
    return [_per_start(names, t) for t in cases(zero_policy, int(cfg.eval.horizon), cfg.env)]


class PopulationEvaluation:
    """The K agents' evaluation rollouts at once; `agents` are the population's AgentRuns (the
    same plant, eval starts, horizon, features and suites: only q_u may differ)."""

    def __init__(self, agents: Sequence, actor: nn.Module, device: torch.device) -> None:
        first = agents[0]
        cfg = first.cfg
        # eval.compile: the same plants and laws with the sample compiled (rlsmc/sim/coupled.py)
        compiled = bool(cfg.eval.get("compile", False))
        self.eager_loop: CoupledPlants = first.loop
        loop = make_loop(cfg, make_physics(cfg), compile=True) if compiled else first.loop
        self.actor, self.device, self.K = actor, device, len(agents)
        self.horizon, self.env_cfg = int(cfg.eval.horizon), cfg.env
        self.q_u = [float(a.cfg.env.q_u) for a in agents]
        self.starts, x0, xhat0 = _starts(cfg, loop.order)
        truths = [loop.true] * len(x0)
        refs = [loop.smc.reference] * len(x0)
        self.suite: Suite | None = None
        if first.selection.evaluator is not None:
            self.suite = first.selection.evaluator.suite
            x0 = x0 + [list(c.x0) for c in self.suite.cases]
            xhat0 = xhat0 + [list(c.xhat0) for c in self.suite.cases]
            truths += [c.true for c in self.suite.cases]
            refs += [c.reference for c in self.suite.cases]
        self.parts = [len(self.starts)] + (
            [len(self.suite.cases)] if self.suite is not None else []
        )
        self.cases = AgentsCases(loop, self.K, x0, xhat0, truths, refs, self.q_u, self.parts)
        self.C = self.cases.C  # copies per agent

    @property
    def loop(self) -> CoupledPlants:
        """The loop the periodic rollouts run on (eval.compile: the compiled one): the cases'
        own, so that setting it changes what they roll out on (one place, not two to agree)."""
        return self.cases.loop

    @loop.setter
    def loop(self, loop: CoupledPlants) -> None:
        self.cases.loop = loop

    def __call__(self, actor: nn.Module | None = None) -> list[Rollouts]:
        """Agent k's (start trajectories, selection-suite trajectory or None) for every k, of the
        stacked `actor` (default: the population's, i.e. its current weights)."""
        policy = stacked_policy(actor or self.actor, self.K, self.C, self.device)
        out = []
        for traj in self.cases(policy, self.horizon, self.env_cfg):
            starts, *suite = split_rows(traj, self.parts)
            out.append((_per_start(self.starts, starts), suite[0] if suite else None))
        return out

    def report_suites(self, suites: Sequence[Suite], actor: nn.Module) -> list[dict[str, Traj]]:
        """Agent k's {suite name: trajectory of its cases} of the stacked `actor`, all suites in
        one rollout (the eager loop: they run once)."""
        loop = self.eager_loop
        cases = [c for s in suites for c in s.cases]
        batch = AgentsCases(
            loop,
            self.K,
            [c.x0 for c in cases],
            [c.xhat0 for c in cases],
            [c.true for c in cases],
            [c.reference for c in cases],
            self.q_u,
            [len(s.cases) for s in suites],  # one rollout per suite in a single run
        )
        policy = stacked_policy(actor, self.K, batch.C, self.device)
        sizes, names = [len(s.cases) for s in suites], [s.name for s in suites]
        return [
            dict(zip(names, split_rows(traj, sizes), strict=True))
            for traj in batch(policy, self.horizon, self.env_cfg)
        ]
