"""scripts/suite_comparison.py's job: the comparison table on a held-out suite (the README's
test-suite table, docs/evaluation.md).

The rows come from one list (conf/comparison/test_suite.yaml; its entries, and the evaluation of
a run that lacks its report: rlsmc/reporting/suite_entries.py). Per run the numbers are the
aggregates of its suite_<suite>.json (rlsmc/evaluation/suite_eval.py): the grid's median and
worst RMS e1, the paper's start [2, −1], the off-range plants' and the other references' medians,
the overall median, and the failures (cases worse than the nominal law, diverged).

Per configuration, over its seeds: the IQM with its 95 % stratified-bootstrap interval
(rlsmc/reporting/aggregate.py: rliable, fixed seed) and the median of every RMS e1 column; the
failures summed over the seeds, with how many seeds had any. A diverged case makes an RMS e1
aggregate null in the JSON; it is read as +inf (a worse value than any finite one).
"""

from __future__ import annotations

import argparse
import csv
import io
import math
import statistics
import sys
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from rlsmc.reporting.aggregate import BOOTSTRAP_REPS, BOOTSTRAP_SEED, iqm_ci
from rlsmc.reporting.markers import parse_into, write_between_markers
from rlsmc.reporting.report import md_table
from rlsmc.reporting.runs import configuration
from rlsmc.reporting.suite_entries import ensure_report, entry_dirs, load_entries
from rlsmc.runtime.errors import ConfigError, usage_error
from rlsmc.runtime.io import atomic_open, read_json

DEFAULT_CONFIG = Path("conf/comparison/test_suite.yaml")
DEFAULT_OUT = Path("docs/results/suite_comparison")


@dataclass(frozen=True)
class Column:
    key: str
    group: str
    stat: str
    header: str


# The RMS e1 columns: (key, suite group, aggregate, header).
COLUMNS = (
    Column("grid_median", "grid", "median_rms_e1", "grid median"),
    Column("grid_worst", "grid", "worst_rms_e1", "grid worst"),
    Column("paper_start", "paper_start", "median_rms_e1", "[2, −1]"),
    Column("plants_median", "plants", "median_rms_e1", "off-range plants median"),
    Column("references_median", "references", "median_rms_e1", "other references median"),
    Column("overall_median", "overall", "median_rms_e1", "overall median"),
)
COUNTS = ("worse_than_nominal", "diverged")  # overall failure counts per run


@dataclass
class RunValues:
    path: Path
    config: str
    values: dict[str, float]  # COLUMNS keys and COUNTS


@dataclass
class Row:
    name: str
    runs: list[RunValues]
    stats: dict[str, dict[str, float]]  # per column: iqm, iqm_low, iqm_high, median, n
    counts: dict[str, int]  # COUNTS summed over the runs, and "failing_seeds"


@dataclass
class Comparison:
    suite: str
    rows: list[Row]
    skipped: list[str]  # entries not in the table, with why
    problems: list[str]  # runs left out of their row (evaluation failed, no report), with why


def _rms(value) -> float:
    return math.inf if value is None else float(value)


def suite_values(report: dict) -> dict[str, float]:
    """The COLUMNS and COUNTS of one run's suite report (a null RMS e1 aggregate: +inf)."""
    agg = report.get("aggregates")
    if not isinstance(agg, dict):
        raise ConfigError("not a suite report (no `aggregates`)")
    out: dict[str, float] = {}
    for c in COLUMNS:
        if c.group not in agg:
            raise ConfigError(f"no group {c.group!r} in its aggregates")
        out[c.key] = _rms(agg[c.group].get(c.stat))
    out |= {k: int(agg["overall"][k]) for k in COUNTS}
    return out


def over_seeds(values: Sequence[float], reps: int = BOOTSTRAP_REPS) -> dict[str, float]:
    """IQM with its 95 % bootstrap interval, and the median; an interval that reaches a diverged
    seed (+inf) is open at +inf rather than NaN."""
    if not values:
        return {
            "n": 0,
            "iqm": math.nan,
            "iqm_low": math.nan,
            "iqm_high": math.nan,
            "median": math.nan,
        }
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # inf − inf in a percentile
        point, low, high = iqm_ci(list(values), reps)
    if len(values) > 1 and reps > 0 and any(math.isinf(v) for v in values):
        low, high = (math.inf if math.isnan(low) else low), math.inf
    return {
        "n": len(values),
        "iqm": point,
        "iqm_low": low,
        "iqm_high": high,
        "median": statistics.median(values),
    }


def summarise(name: str, runs: list[RunValues], reps: int = BOOTSTRAP_REPS) -> Row:
    stats = {c.key: over_seeds([r.values[c.key] for r in runs], reps) for c in COLUMNS}
    counts = {k: sum(int(r.values[k]) for r in runs) for k in COUNTS}
    counts["failing_seeds"] = sum(any(r.values[k] for k in COUNTS) for r in runs)
    return Row(name, runs, stats, counts)


def compare(
    config: str | Path = DEFAULT_CONFIG,
    root: str | Path = ".",
    evaluate: bool = True,
    reps: int = BOOTSTRAP_REPS,
) -> Comparison:
    """Every entry of the list `config` (paths relative to `root`) as a row; entries without a
    run dir (or, with `evaluate` false, without a report) are skipped with a note."""
    root = Path(root)
    suite, entries = load_entries(root / config if not Path(config).is_absolute() else config)
    rows, skipped, problems = [], [], []
    for entry in entries:
        dirs = entry_dirs(entry, root)
        if not dirs:
            skipped.append(f"{entry.name}: no run dir matches {', '.join(entry.runs)}")
            continue
        runs = []
        for d in dirs:
            label = d.relative_to(root) if d.is_relative_to(root) else d
            if evaluate:
                error = ensure_report(entry, d, suite)
                if error is not None:
                    problems.append(f"{label}: evaluation failed ({error})")
                    continue
            report_path = d / f"suite_{suite}.json"
            if not report_path.is_file():
                problems.append(f"{label}: no suite_{suite}.json")
                continue
            try:
                values = suite_values(read_json(report_path))
            except (ConfigError, KeyError, TypeError, ValueError) as err:
                raise ConfigError(f"{report_path}: {err}") from None
            config_label = configuration(d)[1] if (d / ".hydra").is_dir() else "?"
            runs.append(RunValues(Path(label), config_label, values))
        if runs:
            rows.append(summarise(entry.name, runs, reps))
        else:
            skipped.append(f"{entry.name}: no run with a suite_{suite}.json")
    return Comparison(suite, rows, skipped, problems)


def _fmt(x: float) -> str:
    if math.isnan(x):
        return "—"
    return "∞" if math.isinf(x) else f"{x:.3g}"


def _cell(s: dict[str, float], stat: str) -> str:
    if s["n"] == 0:
        return "—"
    if stat == "median" or s["n"] == 1 or math.isnan(s["iqm_low"]):
        return _fmt(s[stat if stat == "median" else "iqm"])
    return f"{_fmt(s['iqm'])} [{_fmt(s['iqm_low'])}, {_fmt(s['iqm_high'])}]"


def _failures(row: Row) -> str:
    c = row.counts
    cell = f"{c['worse_than_nominal']} / {c['diverged']}"
    return cell if len(row.runs) == 1 else f"{cell} ({c['failing_seeds']}/{len(row.runs)})"


FAILURES_HEADER = "failures: worse / diverged (seeds)"


def table(comparison: Comparison, stat: str = "iqm") -> str:
    """One markdown table: a row per configuration, `stat` (iqm: IQM [95 % CI]; median) over
    seeds of every RMS e1 column, the failures and the number of seeds."""
    header = ["configuration", *(c.header for c in COLUMNS), FAILURES_HEADER, "seeds"]
    body = [
        [
            row.name.replace("|", "\\|"),
            *(_cell(row.stats[c.key], stat) for c in COLUMNS),
            _failures(row),
            str(len(row.runs)),
        ]
        for row in comparison.rows
    ]
    return md_table(header, body, right_from=1)


def readme_block(comparison: Comparison, reps: int = BOOTSTRAP_REPS) -> str:
    """What goes between the README's markers: the IQM table, the median table, the notes."""
    parts = [
        f"IQM [95 % CI] over seeds (stratified bootstrap, rliable, {reps} replications, "
        f"seed {BOOTSTRAP_SEED}); one run: its value:",
        "",
        table(comparison, "iqm"),
        "",
        "Median over seeds:",
        "",
        table(comparison, "median"),
    ]
    notes = [f"not in the table: {s}" for s in comparison.skipped]
    notes += [f"left out: {p}" for p in comparison.problems]
    if notes:
        parts += ["", *(f"- {n}" for n in notes)]
    return "\n".join(parts)


def report_markdown(comparison: Comparison, reps: int = BOOTSTRAP_REPS) -> str:
    """The full report: the README block, then every run's numbers and configuration."""
    cols = [c.header for c in COLUMNS]
    per_run = [
        [
            row.name.replace("|", "\\|"),
            str(r.path),
            r.config.replace("|", "\\|"),
            *(_fmt(r.values[c.key]) for c in COLUMNS),
            f"{r.values['worse_than_nominal']} / {r.values['diverged']}",
        ]
        for row in comparison.rows
        for r in row.runs
    ]
    return "\n".join(
        [
            f"# Comparison on the held-out suite `{comparison.suite}`",
            "",
            "Written by `make comparison-suite` (scripts/suite_comparison.py; the rows: "
            "conf/comparison/test_suite.yaml). RMS e1 per group of the suite "
            "(docs/evaluation.md); failures: cases worse than the nominal law alone / diverged, "
            "summed over the seeds (seeds with any).",
            "",
            readme_block(comparison, reps),
            "",
            "## Per run",
            "",
            md_table(
                ["row", "run", "configuration", *cols, "worse / diverged"], per_run, right_from=1
            ),
            "",
        ]
    )


def report_csv(comparison: Comparison) -> str:
    """One line per configuration: per column n, iqm, iqm_low, iqm_high, median; the counts."""
    buf = io.StringIO()
    writer = csv.writer(buf)
    stats = ("n", "iqm", "iqm_low", "iqm_high", "median")
    writer.writerow(
        [
            "configuration",
            "seeds",
            *(f"{c.key}_{s}" for c in COLUMNS for s in stats),
            *COUNTS,
            "failing_seeds",
        ]
    )
    for row in comparison.rows:
        writer.writerow(
            [
                row.name,
                len(row.runs),
                *(repr(float(row.stats[c.key][s])) for c in COLUMNS for s in stats),
                *(row.counts[k] for k in (*COUNTS, "failing_seeds")),
            ]
        )
    return buf.getvalue()


def write(
    comparison: Comparison,
    out: Path | None,
    into: tuple[Path, str] | None,
    reps: int = BOOTSTRAP_REPS,
) -> None:
    if out is not None:
        with atomic_open(out / "report.md") as fh:
            fh.write(report_markdown(comparison, reps))
        with atomic_open(out / "report.csv") as fh:
            fh.write(report_csv(comparison))
    if into is not None:
        write_between_markers(*into, readme_block(comparison, reps))


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="scripts/suite_comparison.py",
        description="One row per configuration of a comparison list: its runs' aggregates on a "
        "held-out suite (evaluated where missing), IQM [95%% CI] and median over seeds.",
    )
    parser.add_argument("--config", type=Path, default=DEFAULT_CONFIG, help="the list of rows")
    parser.add_argument("--root", type=Path, default=Path("."), help="where its paths start")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="report.md, report.csv")
    parser.add_argument("--into", metavar="FILE:MARKER", help="also write the tables into FILE")
    parser.add_argument(
        "--no-evaluate", action="store_true", help="read the reports only; evaluate nothing"
    )
    parser.add_argument("--reps", type=int, default=BOOTSTRAP_REPS, help="bootstrap replications")
    ns = parser.parse_args(argv)
    if ns.reps < 0:
        return usage_error(f"--reps {ns.reps}: must be an integer >= 0")
    into = None
    if ns.into:
        try:
            into = parse_into(ns.into)
        except ValueError as err:
            return usage_error(f"--into {ns.into!r}: {err}")
    try:
        comparison = compare(ns.config, ns.root, not ns.no_evaluate, ns.reps)
    except ConfigError as err:
        return usage_error(str(err))
    write(comparison, ns.out, into, ns.reps)
    sys.stdout.write(readme_block(comparison, ns.reps) + "\n")
    for note in comparison.skipped:
        print(f"suite_comparison: not in the table: {note}", file=sys.stderr)
    for problem in comparison.problems:
        print(f"suite_comparison: left out: {problem}", file=sys.stderr)
    return 1 if comparison.problems else 0
