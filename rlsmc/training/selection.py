"""Model selection on a held-out suite and the reports of the kept policy (docs/evaluation.md).

`trainer.selection_suite` (validation) is evaluated at every periodic evaluation: its overall
aggregates named by `trainer.selection_key` (default (median, p90) RMS e1, compared in order)
select the kept actor under `trainer.keep=best`. `trainer.report_suites`
(test) are evaluated once, on the policy finally kept, and never select: a reported case that
is also a case of the selection suite is refused before training.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from rlsmc.evaluation.aggregates import (
    DEFAULT_SELECTION_KEY,
    selection_aggregates,
    selection_key,
)
from rlsmc.evaluation.rollout import make_tolerances
from rlsmc.evaluation.suite_eval import SuiteEvaluator
from rlsmc.evaluation.suites import Suite, load_suite_node, make_suite
from rlsmc.reporting.suite_report import write_suite_report
from rlsmc.runtime.errors import ConfigError
from rlsmc.runtime.io import write_json

SCALARS = (
    "median_rms_e1",
    "p90_rms_e1",
    "worst_rms_e1",
    "mean_group_median_rms_e1",
    "frac_below_threshold",
    "failures",
)


class Selection:
    def __init__(self, cfg, loop) -> None:
        self.cfg, self.loop = cfg, loop
        name = cfg.trainer.get("selection_suite")
        names = list(cfg.trainer.get("report_suites") or [])
        self.suite = (
            make_suite(load_suite_node(name, "trainer.selection_suite"), cfg) if name else None
        )
        self.reported = [
            make_suite(load_suite_node(n, "trainer.report_suites"), cfg) for n in names
        ]
        selecting = {} if self.suite is None else {c.key(): c.name for c in self.suite.cases}
        for suite in self.reported:
            for case in suite.cases:
                if case.key() in selecting:
                    raise ConfigError(
                        f"trainer.report_suites={names}: case {case.name} of suite {suite.name}"
                        f" is case {selecting[case.key()]} of the selection suite"
                        f" {self.suite.name}"
                    )
        self.evaluator = None if self.suite is None else self._evaluator(self.suite)
        self.key_names = tuple(cfg.trainer.get("selection_key") or DEFAULT_SELECTION_KEY)
        self.select_from = int(cfg.trainer.select_from)
        self.reports: dict[str, dict] = {}  # the latest report of each suite evaluated

    @property
    def active(self) -> bool:
        return self.suite is not None or bool(self.reported)

    def _evaluator(self, suite: Suite) -> SuiteEvaluator:
        tol, threshold = make_tolerances(self.cfg.eval), float(self.cfg.trainer.threshold_rms_e1)
        horizon = int(self.cfg.eval.horizon)
        return SuiteEvaluator(suite, self.loop, self.loop, horizon, self.cfg.env, tol, threshold)

    def score(self, policy: Callable, logger, step: int, traj=None) -> tuple[float, ...]:
        """The selection suite's trainer.selection_key of `policy` (lower is better), logged as
        eval/<suite>/… against env step `step` unless `logger` is None. `traj`: the rollout of
        the suite's cases by `policy` already made (a population's), else rolled out here."""
        report = self.reports[self.evaluator.name] = self.evaluator(policy, "policy", traj)
        overall = selection_aggregates(report["aggregates"])
        if logger is not None:
            name = self.evaluator.name
            logger.scalars({f"eval/{name}/{k}": overall[k] for k in SCALARS}, step)
        return selection_key(overall, self.key_names)

    def improved(
        self, rms: float, counters, policy: Callable, logger, step: int, traj=None
    ) -> bool:
        """Whether the policy just evaluated beats the best so far, noting its score in
        `counters`: by RMS e1 from the training start `rms`, or with a selection suite by that
        suite's trainer.selection_key (scored and logged here; `traj` as in `score`). Before
        episode trainer.select_from nothing is kept (the suite is still scored and logged)."""
        eligible = counters.episodes >= self.select_from
        if self.suite is None:
            better = eligible and rms < counters.best_rms_e1  # NaN never wins
            if better:
                counters.best_rms_e1 = rms
            return better
        key = self.score(policy, logger, step, traj)
        better = eligible and key < tuple(counters.best_validation or (float("inf"),) * len(key))
        if better:
            counters.best_validation = list(key)
        return better

    def report_evaluators(self) -> dict[str, SuiteEvaluator]:
        """The report suites' evaluators (each rolls the nominal law out on its cases once)."""
        return {suite.name: self._evaluator(suite) for suite in self.reported}

    def report(
        self,
        policy: Callable,
        out: Path,
        trajs: dict | None = None,
        evaluators: dict[str, SuiteEvaluator] | None = None,
    ) -> dict[str, dict]:
        """Once, after selection: every report suite on the kept policy (and the selection
        suite's latest report), written as suite_<name>.{json,md}; {name: aggregates}.
        `trajs` ({suite: rollout of its cases by `policy`}) and `evaluators` (report_evaluators)
        made elsewhere (a population's, for all its agents at once), else made here."""
        evaluators = evaluators if evaluators is not None else self.report_evaluators()
        for suite in self.reported:
            traj = None if trajs is None else trajs[suite.name]
            self.reports[suite.name] = evaluators[suite.name](policy, "policy", traj)
        for name, report in self.reports.items():
            write_json(out / f"suite_{name}.json", report)
            write_suite_report(out / f"suite_{name}.json")
        return {name: r["aggregates"] for name, r in self.reports.items()}
