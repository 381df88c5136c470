"""A suite's evaluation: all its cases as ONE batched rollout (each copy with its own start,
reference and truth: rollout's `stacked` and `reference`), per-case metrics, aggregates per
group and overall, and the same cases under the nominal law alone for the failure count.
"""

from __future__ import annotations

import dataclasses
import math

import torch
from torch import Tensor

from rlsmc.dynamics.plants import NormalFormPlant
from rlsmc.dynamics.reference import Reference, batch_references
from rlsmc.evaluation.aggregates import aggregate
from rlsmc.evaluation.rollout import Policy, Tolerances, rollout, trajectory_metrics, zero_policy
from rlsmc.evaluation.suites import Suite
from rlsmc.sim.coupled import CoupledPlants


@dataclasses.dataclass
class SuiteBatch:
    """A suite's cases as the tensors of one rollout of B = len(cases) copies."""

    suite: Suite
    x0: Tensor  # [B, n]
    xhat0: Tensor  # [B, n]
    stacked: NormalFormPlant  # (truth, model) per copy: CoupledPlants.with_truths
    reference: Reference  # per copy: batch_references


def batch_suite(suite: Suite, loop: CoupledPlants) -> SuiteBatch:
    cases = suite.cases
    return SuiteBatch(
        suite,
        torch.tensor([c.x0 for c in cases], dtype=loop.dtype),
        torch.tensor([c.xhat0 for c in cases], dtype=loop.dtype),
        loop.with_truths([c.true for c in cases]),
        batch_references([c.reference for c in cases], loop.dtype),
    )


def rollout_suite(
    loop: CoupledPlants, policy: Policy, batch: SuiteBatch, horizon: int, env_cfg
) -> dict[str, Tensor]:
    """THE rollout (divergence-safe) of every case at once, with the env config's features and
    reward weights."""
    return rollout(
        loop,
        policy,
        batch.x0,
        batch.xhat0,
        horizon,
        env_cfg.features,
        env_cfg.q,
        float(env_cfg.q_u),
        float(env_cfg.divergence_bound),
        stacked=batch.stacked,
        reference=batch.reference,
        error_power=float(env_cfg.error_power),
    )


def case_metrics(loop: CoupledPlants, traj: dict[str, Tensor], tol: Tolerances) -> list[dict]:
    """full_metrics of every copy, with `diverged`."""
    out = []
    for i in range(traj["x"].shape[0]):
        m = trajectory_metrics(traj, loop.ts, tol, index=i)
        m["diverged"] = bool(traj["diverged"][i, -1])
        out.append(m)
    return out


class SuiteEvaluator:
    """Evaluates policies on one suite: the nominal law's results on its cases are computed once
    (`nominal_loop`: the nominal law, u1 = 0), each call rolls the policy out on `loop`."""

    def __init__(
        self,
        suite: Suite,
        loop: CoupledPlants,
        nominal_loop: CoupledPlants,
        horizon: int,
        env_cfg,
        tol: Tolerances,
        threshold: float,
    ) -> None:
        self.suite, self.loop, self.horizon, self.env_cfg = suite, loop, horizon, env_cfg
        self.tol, self.threshold = tol, float(threshold)
        self.batch = batch_suite(suite, loop)
        nominal = rollout_suite(nominal_loop, zero_policy, self.batch, horizon, env_cfg)
        self.nominal = case_metrics(nominal_loop, nominal, tol)

    @property
    def name(self) -> str:
        return self.suite.name

    def __call__(
        self, policy: Policy, controller: str, traj: dict[str, Tensor] | None = None
    ) -> dict:
        """The suite's report for `policy` on the loop's law (`controller` names it). `traj`:
        the rollout of the cases in order (copy i: case i) already made by `policy` (a
        population rolls all its agents' at once), else rolled out here."""
        if traj is None:
            traj = rollout_suite(self.loop, policy, self.batch, self.horizon, self.env_cfg)
        return suite_report(self, case_metrics(self.loop, traj, self.tol), controller)


def suite_report(ev: SuiteEvaluator, metrics: list[dict], controller: str) -> dict:
    """Cases with metrics, aggregates per group and overall, the nominal law's alongside."""
    suite, nominal = ev.suite, ev.nominal
    rms = [m["rms_e"][0] for m in metrics]
    dead = [m["diverged"] for m in metrics]
    nom_rms = [m["rms_e"][0] for m in nominal]
    nom_dead = [m["diverged"] for m in nominal]

    def agg(idx, values, died):
        return aggregate(
            [values[i] for i in idx],
            [died[i] for i in idx],
            [nom_rms[i] for i in idx],
            [nom_dead[i] for i in idx],
            ev.threshold,
        )

    sets = {"overall": list(range(len(suite.cases)))}
    sets |= {g: [i for i, c in enumerate(suite.cases) if c.group == g] for g in suite.groups}
    cases = []
    for i, c in enumerate(suite.cases):
        nominal_i = math.inf if nom_dead[i] else nom_rms[i]
        failure = "diverged" if dead[i] else "worse_than_nominal" if rms[i] > nominal_i else None
        cases.append(
            {
                "name": c.name,
                "group": c.group,
                "label": c.label,
                "x0": list(c.x0),
                "xhat0": list(c.xhat0),
                "reference": c.reference_node,
                "plant": c.plant_node,
                "metrics": metrics[i],
                "nominal_rms_e1": nom_rms[i],
                "nominal_diverged": nom_dead[i],
                "failure": failure,
            }
        )
    grids = {
        g: {
            "x1": grid.x1,
            "x2": grid.x2,
            "rms_e1": [[None if dead[i] else rms[i] for i in row] for row in grid.index],
            "nominal_rms_e1": [
                [None if nom_dead[i] else nom_rms[i] for i in row] for row in grid.index
            ],
        }
        for g, grid in suite.grids.items()
    }
    return {
        "suite": suite.name,
        "controller": controller,
        "law": ev.loop.law,
        "threshold_rms_e1": ev.threshold,
        "horizon": ev.horizon,
        "aggregates": {k: agg(idx, rms, dead) for k, idx in sets.items()},
        "nominal": {"aggregates": {k: agg(idx, nom_rms, nom_dead) for k, idx in sets.items()}},
        "grids": grids,
        "cases": cases,
    }
