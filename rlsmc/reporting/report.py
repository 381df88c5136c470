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
markers (the README's comparison table). A training run's held-out suite aggregates
(final.suites) are columns <suite>/<group>/<aggregate>; `--suite NAME` adds that suite's usual
ones: every group's median and worst RMS e1, and the cases worse than the nominal law and
diverged over the whole suite.
"""

from __future__ import annotations

import argparse
import csv
import io
import itertools
import math
import statistics
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from rlsmc.reporting.aggregate import BOOTSTRAP_REPS, BOOTSTRAP_SEED, CONFIDENCE, iqm_ci
from rlsmc.reporting.markers import parse_into, write_between_markers
from rlsmc.reporting.runs import (
    DEFAULT_METRICS,
    FIRST_STARTS,
    START_METRICS,
    SUITE_AGGREGATES,
    Failure,
    Run,
    collect,
    job_dirs,
)
from rlsmc.runtime.errors import ConfigError, usage_error
from rlsmc.runtime.io import atomic_open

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


def suite_columns(runs: Sequence[Run], suite: str) -> list[str]:
    """`suite`'s columns (--suite): each group's median and worst RMS e1 (groups in the order
    the runs report them; overall last), then overall's failures."""
    groups: list[str] = []
    for run in runs:
        for key in run.values:
            name, _, rest = key.partition("/")
            group = rest.partition("/")[0]
            if name == suite and rest.count("/") == 1 and group not in groups:
                groups.append(group)
    groups.sort(key=lambda g: g == "overall")
    cols = [f"{suite}/{g}/{k}" for g in groups for k in ("median_rms_e1", "worst_rms_e1")]
    return cols + [f"{suite}/overall/{k}" for k in ("worse_than_nominal", "diverged")]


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


def md_table(
    header: Sequence[str], rows: Sequence[Sequence[str]], right_from: int | None = None
) -> str:
    """A markdown table; columns from index `right_from` on right-aligned (None: none)."""
    align = [
        "---:" if right_from is not None and i >= right_from else "---" for i in range(len(header))
    ]
    lines = ["| " + " | ".join(header) + " |", "|" + "".join(a + "|" for a in align)]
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
    return md_table(["configuration", "runs", *cols], rows)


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
    parts += [md_table(["run", "configuration", "seed", *cols], rows), ""]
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
        "--suite",
        metavar="NAME",
        help="add the held-out suite NAME's columns (training runs' final.suites.NAME): each "
        "group's median and worst RMS e1, the cases worse than nominal and diverged",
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
        return usage_error(f"{missing[0]}: not a directory")
    if not job_dirs(ns.paths):
        return usage_error(f"{' '.join(map(str, ns.paths))}: no run dirs (.hydra/) found")
    columns = [c.strip() for c in ns.columns.split(",") if c.strip()] if ns.columns else None
    for col in columns or ():
        metric, _, start = col.partition("/")
        known = metric in RUN_METRICS if not start else metric in ("rms_e1", *START_METRICS)
        known |= col.count("/") == 2 and col.rsplit("/", 1)[1] in SUITE_AGGREGATES
        if not known:
            return usage_error(
                f"--columns: {col!r} is not <metric>/<start>, <suite>/<group>/<aggregate> "
                "or a run metric"
            )

    into = None
    if ns.into:
        try:
            into = parse_into(ns.into)
        except ValueError as err:
            return usage_error(f"--into {ns.into!r}: {err}")
    if ns.reps < 0:
        return usage_error(f"--reps {ns.reps}: must be an integer >= 0")
    try:
        if ns.suite:
            runs, _, _ = collect(ns.paths)
            extra = suite_columns(runs, ns.suite)
            if not any(c in r.values for r in runs for c in extra):
                return usage_error(f"--suite {ns.suite}: no run reports final.suites.{ns.suite}")
            columns = (columns or _columns(runs)) + extra
        written = report(ns.paths, ns.out, columns, into, ns.into_stat, ns.reps)
    except ConfigError as err:  # a run dir's file that is not what it should be
        return usage_error(str(err))
    sys.stdout.write(written["report.md"].read_text())
    return 0
