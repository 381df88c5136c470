"""scripts/report.py's job: aggregate run dirs' metrics.json into tables (docs/evaluation.md).

A run is a Hydra job dir (it holds .hydra/). Its configuration is its .hydra/overrides.yaml
without the keys that do not change what it computes (IGNORED, and hydra.*), together with the
script that ran it (train | evaluate); runs with the same configuration are seeds of it. A run
failed if it has a failure.json, or no metrics.json.

Per run: RMS e1 and RMS x1 − y from every named start (train: final.<start>; evaluate:
starts.<start>, or the flat metrics from eval.x0 for older runs), episodes_to_threshold and wall
time (train runs). Per configuration: mean ± sample standard deviation (ddof = 1) over its runs,
the median, and the interquartile mean with its 95 % stratified-bootstrap confidence interval
(rlsmc/reporting/aggregate.py: rliable, `--reps` replications, a fixed seed);
episodes_to_threshold over the runs that reached it with how many did. `--columns` picks other
per-start metrics (docs/metrics.md; a run without one shows —), `--into FILE:MARKER` also puts
a per-configuration table (`--into-stat`: mean ± std, IQM [CI] or median) into a file between
markers (the README's comparison table).
"""

from __future__ import annotations

import argparse
import csv
import io
import itertools
import math
import os
import re
import statistics
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from rlsmc.reporting.aggregate import BOOTSTRAP_REPS, BOOTSTRAP_SEED, CONFIDENCE, iqm_ci
from rlsmc.runtime.errors import ConfigError
from rlsmc.runtime.io import atomic_open, read_json, read_yaml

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
RUN_METRICS = ("episodes_to_threshold", "wall_time_s")
CSV_STATS = ("mean", "std", "n", "median", "iqm", "iqm_low", "iqm_high")  # per column
IQM_NOTE = (
    "IQM: the mean of the middle 50 % of the runs; [low, high]: its 95 % percentile interval "
    "from a stratified bootstrap over the runs (rliable, {reps} replications, seed {seed}); "
    "one run: its value alone."
)
STATS = ("mean", "iqm", "median")  # what a per-configuration table shows (--into-stat)
TITLES = {
    "mean": "mean ± std over seeds",
    "iqm": f"IQM [{CONFIDENCE:.0%} CI] over seeds",
    "median": "median over seeds",
}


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
    in the order of its grid)."""
    found: dict[Path, None] = {}
    for path in paths:
        below = {p.parent for p in path.rglob(".hydra") if p.is_dir()}
        if (path / ".hydra").is_dir():
            below.add(path)
        found |= dict.fromkeys(sorted(below, key=_natural))
    return list(found)


def _override_key(override: str) -> str:
    return override.split("=", 1)[0].lstrip("~+")


def configuration(job: Path) -> tuple[str, str]:
    """(script, label) of a job: overrides minus IGNORED and hydra.*, sorted."""
    overrides = read_yaml(job / ".hydra" / "overrides.yaml") or []
    if not isinstance(overrides, list) or not all(isinstance(o, str) for o in overrides):
        raise ConfigError(f"{job / '.hydra' / 'overrides.yaml'}: not a list of overrides")
    kept = sorted(
        o
        for o in overrides
        if _override_key(o) not in IGNORED and not _override_key(o).startswith("hydra.")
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


def _columns(runs: Sequence[Run], columns: Sequence[str] | None = None) -> list[str]:
    """The asked-for columns in their order; by default rms_e1 then rms_track per start
    (train_start, generalisation first), then episodes_to_threshold and wall_time_s."""
    if columns:
        return list(columns)
    keys: list[str] = []
    for run in runs:
        keys += [k for k in run.values if k not in keys and k.split("/")[0] in DEFAULT_METRICS]
    keys += [k for run in runs for k in RUN_METRICS if k in run.values]
    keys = list(dict.fromkeys(keys))
    tail = [k for k in RUN_METRICS if k in keys]
    rank = {
        f"{m}/{s}": i
        for i, (m, s) in enumerate(itertools.product(("rms_e1", "rms_track"), FIRST_STARTS))
    }
    metric_rank = {"rms_e1": 0, "rms_track": 1}
    head = sorted(
        (k for k in keys if k not in tail),
        key=lambda k: (rank.get(k, len(rank)), metric_rank.get(k.split("/")[0], 2), k),
    )
    return head + tail


def mean_std(values: Sequence[float]) -> tuple[float, float]:
    """Mean and sample standard deviation (ddof = 1; NaN for a single value)."""
    n = len(values)
    mean = math.fsum(values) / n
    std = math.sqrt(math.fsum((v - mean) ** 2 for v in values) / (n - 1)) if n > 1 else math.nan
    return mean, std


@dataclass
class Summary:
    config: str
    runs: list[Run]
    stats: dict[str, dict[str, float | int]]


def summarise(
    runs: Sequence[Run], columns: Sequence[str] | None = None, reps: int = BOOTSTRAP_REPS
) -> list[Summary]:
    """Per configuration (in order of first appearance): per column mean, std, n (values
    present), median, iqm with iqm_low, iqm_high (its bootstrap CI from `reps` replications;
    NaN for fewer than 2 values); episodes_to_threshold also `reached` (runs that reached it)
    of `of` runs."""
    groups: dict[str, list[Run]] = {}
    for run in runs:
        groups.setdefault(run.config, []).append(run)
    out = []
    for config, members in groups.items():
        stats = {}
        for col in _columns(members, columns):
            values = [r.values.get(col) for r in members]
            present = [float(v) for v in values if v is not None and math.isfinite(float(v))]
            mean, std = mean_std(present) if present else (math.nan, math.nan)
            median = statistics.median(present) if present else math.nan
            iqm, low, high = iqm_ci(present, reps)
            stats[col] = {"mean": mean, "std": std, "n": len(present), "median": median}
            stats[col] |= {"iqm": iqm, "iqm_low": low, "iqm_high": high}
            trained = [r for r in members if r.script.startswith("train")]  # train, train_peer
            if col == "episodes_to_threshold" and trained:
                stats[col] |= {"reached": len(present), "of": len(trained)}
        out.append(Summary(config, members, stats))
    return out


def _fmt(x: float | None) -> str:
    return "—" if x is None or not math.isfinite(x) else f"{x:.4g}"


def _value(s: dict, stat: str) -> str:
    """One statistic of a column: mean ± std, IQM [low, high], or the median; a single value
    alone."""
    if s["n"] == 0:
        return "—"
    if stat == "median":
        return _fmt(s["median"])
    if stat == "iqm":
        if not math.isfinite(s["iqm_low"]):
            return _fmt(s["iqm"])
        return f"{_fmt(s['iqm'])} [{_fmt(s['iqm_low'])}, {_fmt(s['iqm_high'])}]"
    if not math.isfinite(s["std"]):
        return _fmt(s["mean"])
    return f"{_fmt(s['mean'])} ± {_fmt(s['std'])}"


def _cell(col: str, s: dict, stat: str = "mean") -> str:
    if col == "episodes_to_threshold" and "reached" in s:
        return f"{_fmt(s[stat]) if stat != 'iqm' else _value(s, stat)} ({s['reached']}/{s['of']})"
    return _value(s, stat)


def _md_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def configuration_table(
    summaries: Sequence[Summary], cols: Sequence[str], stat: str = "mean"
) -> str:
    """The per-configuration markdown table of `stat` (STATS) over seeds."""
    rows = [
        [s.config.replace("|", "\\|"), str(len(s.runs))]
        + [_cell(c, s.stats[c], stat) if c in s.stats else "—" for c in cols]
        for s in summaries
    ]
    return _md_table(["configuration", "runs", *cols], rows)


def markdown(
    summaries: Sequence[Summary],
    runs: Sequence[Run],
    failures: Sequence[Failure],
    columns: Sequence[str] | None = None,
    reps: int = BOOTSTRAP_REPS,
) -> str:
    cols = _columns(runs, columns)
    parts = []
    for stat in STATS:
        parts += [f"## Per configuration ({TITLES[stat]})", ""]
        if stat == "iqm":
            parts += [IQM_NOTE.format(reps=reps, seed=BOOTSTRAP_SEED), ""]
        parts += [configuration_table(summaries, cols, stat), ""]
    parts += ["## Per run", ""]
    rows = [
        [r.name, r.config, "—" if r.seed is None else str(r.seed)]
        + [_fmt(r.values.get(c)) for c in cols]
        for r in runs
    ]
    parts += [_md_table(["run", "configuration", "seed", *cols], rows), ""]
    parts += [f"## Failed runs ({len(failures)})", ""]
    parts += [f"- `{f.name}`: {f.reason}" for f in failures] or ["none"]
    return "\n".join(parts) + "\n"


def summary_csv(
    summaries: Sequence[Summary], runs: Sequence[Run], columns: Sequence[str] | None = None
) -> str:
    cols = _columns(runs, columns)
    header = ["configuration", "runs"]
    for c in cols:
        header += [f"{c}_{k}" for k in CSV_STATS]
    buf = io.StringIO()
    writer = csv.writer(buf)
    writer.writerow(header)
    for s in summaries:
        row: list = [s.config, len(s.runs)]
        for c in cols:
            st = s.stats.get(c, {"n": 0})
            row += [st["n"] if k == "n" else repr(st.get(k, math.nan)) for k in CSV_STATS]
        writer.writerow(row)
    return buf.getvalue()


def runs_csv(
    runs: Sequence[Run], failures: Sequence[Failure], columns: Sequence[str] | None = None
) -> str:
    cols = _columns(runs, columns)
    buf = io.StringIO()
    writer = csv.writer(buf)
    writer.writerow(["run", "configuration", "seed", "status", *cols])
    for r in runs:
        values = ["" if r.values.get(c) is None else repr(float(r.values[c])) for c in cols]
        writer.writerow([r.name, r.config, "" if r.seed is None else r.seed, "ok", *values])
    for f in failures:
        writer.writerow([f.name, "", "", f"failed: {f.reason}", *[""] * len(cols)])
    return buf.getvalue()


def replace_between_markers(text: str, marker: str, table: str) -> str:
    """`text` with the lines between `<!-- <marker>:start -->` and `<!-- <marker>:end -->`
    replaced by `table`; ValueError if the markers are missing or out of order."""
    start, end = f"<!-- {marker}:start -->", f"<!-- {marker}:end -->"
    i, j = text.find(start), text.find(end)
    if i < 0 or j < i:
        raise ValueError(f"markers {start} … {end} not found in order")
    return text[: i + len(start)] + "\n" + table + "\n" + text[j:]


def parse_into(spec: str) -> tuple[Path, str]:
    """FILE:MARKER of an `--into` option: an existing FILE holding the marker pair; ValueError
    naming what is wrong otherwise."""
    file, _, marker = spec.rpartition(":")
    target = Path(file)
    if not file or not marker or not target.is_file():
        raise ValueError("must be FILE:MARKER with an existing FILE")
    replace_between_markers(target.read_text(), marker, "")
    return target, marker


def write_between_markers(target: Path, marker: str, table: str) -> None:
    """Put `table` between the marker pair in `target`, atomically."""
    text = replace_between_markers(target.read_text(), marker, table)
    with atomic_open(target) as fh:
        fh.write(text)


def report(
    paths: Sequence[Path],
    out: Path | None = None,
    columns: Sequence[str] | None = None,
    into: tuple[Path, str] | None = None,
    into_stat: str = "mean",
    reps: int = BOOTSTRAP_REPS,
) -> dict[str, Path]:
    """Write report.md, report.csv (per configuration) and runs.csv (per run) into `out`
    (default: the one given dir, else the inputs' common parent), and the per-configuration
    table of `into_stat` into `into` = (file, marker) if given; returns the paths of the
    three. `reps`: bootstrap replications of each IQM interval (0: none)."""
    runs, failures, root = collect(paths)
    summaries = summarise(runs, columns, reps)
    folder = out or (paths[0] if len(paths) == 1 else root)
    texts = {
        "report.md": markdown(summaries, runs, failures, columns, reps),
        "report.csv": summary_csv(summaries, runs, columns),
        "runs.csv": runs_csv(runs, failures, columns),
    }
    written = {}
    for name, text in texts.items():
        with atomic_open(Path(folder) / name) as fh:
            fh.write(text)
        written[name] = Path(folder) / name
    if into is not None:
        table = configuration_table(summaries, _columns(runs, columns), into_stat)
        write_between_markers(*into, table)
    return written


def _error(message: str) -> int:
    print(f"rlsmc: error: {message}", file=sys.stderr)
    return 2


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="scripts/report.py",
        description="Aggregate runs' metrics.json (a multirun dir, or run dirs) into tables.",
    )
    parser.add_argument("paths", nargs="+", type=Path, help="multirun dir(s) or run dirs")
    parser.add_argument("--out", type=Path, help="folder for report.md, report.csv, runs.csv")
    parser.add_argument(
        "--columns",
        help="comma-separated columns: <metric>/<start> (rms_e1, "
        + ", ".join(START_METRICS)
        + "), "
        + ", ".join(RUN_METRICS),
    )
    parser.add_argument(
        "--into",
        metavar="FILE:MARKER",
        help="also put the per-configuration table into FILE between "
        "<!-- MARKER:start --> and <!-- MARKER:end -->",
    )
    parser.add_argument(
        "--into-stat",
        choices=STATS,
        default="mean",
        help="what the --into table shows: mean ± std (default), IQM [95%% CI], or the median",
    )
    parser.add_argument(
        "--reps",
        type=int,
        default=BOOTSTRAP_REPS,
        help=f"bootstrap replications of each IQM interval (default {BOOTSTRAP_REPS}; 0: none)",
    )
    ns = parser.parse_args(argv)
    missing = [p for p in ns.paths if not p.is_dir()]
    if missing:
        return _error(f"{missing[0]}: not a directory")
    if not job_dirs(ns.paths):
        return _error(f"{' '.join(map(str, ns.paths))}: no run dirs (.hydra/) found")
    columns = [c.strip() for c in ns.columns.split(",") if c.strip()] if ns.columns else None
    for col in columns or ():
        metric, _, start = col.partition("/")
        known = metric in RUN_METRICS if not start else metric in ("rms_e1", *START_METRICS)
        if not known:
            return _error(f"--columns: {col!r} is not <metric>/<start> or a run metric")
    into = None
    if ns.into:
        try:
            into = parse_into(ns.into)
        except ValueError as err:
            return _error(f"--into {ns.into!r}: {err}")
    if ns.reps < 0:
        return _error(f"--reps {ns.reps}: must be an integer >= 0")
    try:
        written = report(ns.paths, ns.out, columns, into, ns.into_stat, ns.reps)
    except ConfigError as err:  # a run dir's file that is not what it should be
        return _error(str(err))
    sys.stdout.write(written["report.md"].read_text())
    return 0
