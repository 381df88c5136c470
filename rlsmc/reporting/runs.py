"""Run dirs read back as data (scripts/report.py, learning curves): the Hydra job dirs below some
paths, each job's configuration label (its overrides without IGNORED and hydra.*) and the
numbers its metrics.json reports; failed jobs (failure.json, or no metrics.json) apart."""

from __future__ import annotations

import os
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from rlsmc.runtime.errors import ConfigError
from rlsmc.runtime.io import read_json, read_yaml
from rlsmc.runtime.preflight import override_key

POPULATION = "population.json"  # a population's run dir: its agents' dirs are the runs
IGNORED = ("seed", "trainer.resume", "trainer.progress", "debug")  # do not change the result
FIRST_STARTS = ("train_start", "generalisation")
DEFAULT_METRICS = ("rms_e1", "rms_track")  # per start, when no --columns are asked for
# Scalar per-start metrics of docs/metrics.md that --columns may name as <metric>/<start>.
START_METRICS = (
    "rms_track",
    "iae_e1",
    "ise_e1",
    "itae_e1",
    "max_abs_e1",
    "tv_u",
    "effort_u",
    "sign_flips_du",
    "settling_time_e1",
    "reaching_time_sigma",
    "return",
)
# A training run's held-out suite aggregates (final.suites.<suite>.<group>) that --columns may
# name as <suite>/<group>/<aggregate> (docs/evaluation.md), and report.py --suite shows.
SUITE_AGGREGATES = (
    "median_rms_e1",
    "p90_rms_e1",
    "worst_rms_e1",
    "frac_below_threshold",
    "worse_than_nominal",
    "diverged",
)


@dataclass
class Run:
    name: str
    path: Path
    script: str  # train | evaluate
    config: str  # the configuration label: "<script>: <overrides>"
    seed: int | None
    values: dict[str, float | None] = field(default_factory=dict)


@dataclass
class Failure:
    name: str
    reason: str


def _natural(path: Path) -> list:
    """Sort key reading digit runs as numbers: a sweep's job 2 before job 10."""
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", str(path))]


def job_dirs(paths: Sequence[Path]) -> list[Path]:
    """Every Hydra job dir at or below the given paths: the paths in the order given, the job
    dirs below each one in natural order (a sweep's jobs by number, so its configurations come
    in the order of its grid). A population's dir is not a job; its agent_<k>/ dirs are."""
    found: dict[Path, None] = {}
    for path in paths:
        below = {p.parent for p in path.rglob(".hydra") if p.is_dir()}
        if (path / ".hydra").is_dir():
            below.add(path)
        below = {job for job in below if not (job / POPULATION).is_file()}
        found |= dict.fromkeys(sorted(below, key=_natural))
    return list(found)


def configuration(job: Path) -> tuple[str, str]:
    """(script, label) of a job: overrides minus IGNORED and hydra.*, sorted."""
    overrides = read_yaml(job / ".hydra" / "overrides.yaml") or []
    if not isinstance(overrides, list) or not all(isinstance(o, str) for o in overrides):
        raise ConfigError(f"{job / '.hydra' / 'overrides.yaml'}: not a list of overrides")
    kept = sorted(
        o
        for o in overrides
        if override_key(o) not in IGNORED and not override_key(o).startswith("hydra.")
    )
    script = "?"
    hydra_yaml = job / ".hydra" / "hydra.yaml"
    if hydra_yaml.is_file():
        hydra = read_yaml(hydra_yaml)
        try:
            script = str(hydra["hydra"]["job"]["name"])
        except (TypeError, KeyError):
            raise ConfigError(f"{hydra_yaml}: no hydra.job.name") from None
    return script, f"{script}: {' '.join(kept) or '(defaults)'}"


def _mapping(value, path: Path) -> dict:
    if not isinstance(value, dict):
        raise ConfigError(f"{path}: not a JSON object")
    return value


def _first(values) -> float | None:
    return None if values is None else values[0]


def run_values(metrics: dict) -> dict[str, float | None]:
    """The reported numbers of one run's metrics.json."""
    if "final" in metrics:  # a training run (final.suites: suite aggregates, not a start)
        starts = {k: v for k, v in metrics["final"].items() if k != "suites"}
    elif "starts" in metrics:  # an evaluation run
        starts = metrics["starts"]
    else:  # an evaluation run from before named starts: its eval.x0
        starts = {f"x0={metrics.get('x0')}": metrics}
    out: dict[str, float | None] = {}
    for name, m in starts.items():
        out[f"rms_e1/{name}"] = _first(m.get("rms_e"))
        out |= {f"{k}/{name}": m[k] for k in START_METRICS if m.get(k) is not None}
    if "final" in metrics:
        out["episodes_to_threshold"] = metrics.get("episodes_to_threshold")
        out["wall_time_s"] = metrics.get("wall_time_s")
        for suite, groups in (metrics["final"].get("suites") or {}).items():
            for group, agg in groups.items():
                out |= {f"{suite}/{group}/{k}": agg[k] for k in SUITE_AGGREGATES if k in agg}
    return out


def collect(paths: Sequence[Path]) -> tuple[list[Run], list[Failure], Path]:
    """The runs and failed runs under `paths`, named relative to their common root."""
    jobs = job_dirs(paths)
    roots = [str(p.resolve()) for p in paths]
    root = Path(os.path.commonpath(roots)) if roots else Path(".")
    if len(paths) == 1 and (paths[0] / ".hydra").is_dir():
        root = paths[0].resolve().parent
    runs, failures = [], []
    for job in jobs:
        name = os.path.relpath(job.resolve(), root)
        if (job / "failure.json").is_file():
            info = _mapping(read_json(job / "failure.json"), job / "failure.json")
            failures.append(Failure(name, f"{info.get('error', '?')}: {info.get('message', '')}"))
            continue
        if not (job / "metrics.json").is_file():
            failures.append(Failure(name, "no metrics.json (unfinished or killed)"))
            continue
        metrics = _mapping(read_json(job / "metrics.json"), job / "metrics.json")
        script, label = configuration(job)
        seed = metrics.get("seed")
        if seed is None and (job / ".hydra" / "config.yaml").is_file():
            config = read_yaml(job / ".hydra" / "config.yaml")
            seed = config.get("seed") if isinstance(config, dict) else None
        runs.append(Run(name, job, script, label, seed, run_values(metrics)))
    return runs, failures, root
