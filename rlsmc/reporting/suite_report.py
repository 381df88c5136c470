"""A suite's readable report from its suite_<name>.json (rlsmc/evaluation/suite_eval.py):
suite_<name>.md (aggregates per group and overall beside the nominal law's, then every case)
and suite_<name>_<group>.png (RMS e1 over each grid group's starts), beside the JSON.

`evaluate_with_reports` is scripts/evaluate.py's job: rlsmc.evaluation.run.evaluate, then these
reports for its suite.
"""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from omegaconf import DictConfig

from rlsmc.evaluation.run import evaluate
from rlsmc.reporting.plots import robustness_map_figure
from rlsmc.runtime.io import atomic_open

COLUMNS = ("median_rms_e1", "p90_rms_e1", "worst_rms_e1", "frac_below_threshold", "failures")


def evaluate_with_reports(cfg: DictConfig) -> dict:
    """scripts/evaluate.py: evaluate(cfg), then the suite's markdown table and figure."""
    metrics = evaluate(cfg)
    for name in metrics.get("suites", {}):
        write_suite_report(Path(cfg.paths.output_dir) / f"suite_{name}.json")
    return metrics


def write_suite_report(json_path: str | Path) -> list[Path]:
    """suite_<name>.md and one robustness map per grid group, beside `json_path`."""
    json_path = Path(json_path)
    report = json.loads(json_path.read_text())
    stem = json_path.with_suffix("")
    md = stem.with_suffix(".md")
    with atomic_open(md) as fh:
        fh.write(suite_markdown(report))
    written = [md]
    for group, grid in report["grids"].items():
        values = np.array(
            [[np.nan if v is None else v for v in row] for row in grid["rms_e1"]], dtype=float
        )
        fig = robustness_map_figure(
            np.array(grid["x1"]),
            np.array(grid["x2"]),
            values,
            f"{report['controller']}: RMS $e_1$ over suite {report['suite']}'s {group}"
            " (blank: diverged)",
        )
        path = Path(f"{stem}_{group}.png")
        with atomic_open(path, "wb") as fh:
            fig.savefig(fh, format="png", dpi=110)
        plt.close(fig)
        written.append(path)
    return written


def _num(v) -> str:
    return "diverged" if v is None else f"{v:.4g}" if isinstance(v, float) else str(v)


def suite_markdown(report: dict) -> str:
    thr = report["threshold_rms_e1"]
    agg, nominal = report["aggregates"], report["nominal"]["aggregates"]
    lines = [
        f"# Suite `{report['suite']}`: controller `{report['controller']}`",
        "",
        f"RMS e1 over {report['horizon']} samples per case; a case fails when it diverged or"
        " its RMS e1 is above the nominal law's alone on the same case (worst = diverged: a"
        " case diverged).",
        "",
        f"| group | cases | median RMS e1 | p90 | worst | ≤ {thr:g} | failures"
        " | nominal median | nominal p90 |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for group in [g for g in agg if g != "overall"] + ["overall"]:
        a, n = agg[group], nominal[group]
        cells = [_num(a[k]) for k in COLUMNS]
        cells[3] = f"{a['frac_below_threshold']:.0%}"
        lines.append(
            f"| {group} | {a['cases']} | {' | '.join(cells)} | {_num(n['median_rms_e1'])}"
            f" | {_num(n['p90_rms_e1'])} |"
        )
    lines += [
        "",
        "| case | group | x0 | x̂0 | changes | RMS e1 | nominal RMS e1 | failure |",
        "|---|---|---|---|---|---:|---:|---|",
    ]
    for c in report["cases"]:
        rms = None if c["metrics"]["diverged"] else c["metrics"]["rms_e"][0]
        nom = None if c["nominal_diverged"] else c["nominal_rms_e1"]
        lines.append(
            f"| {c['name']} | {c['group']} | {_vec(c['x0'])} | {_vec(c['xhat0'])} | {c['label']}"
            f" | {_num(rms)} | {_num(nom)} | {c['failure'] or ''} |"
        )
    return "\n".join(lines) + "\n"


def _vec(v) -> str:
    return "[" + ", ".join(f"{x:g}" for x in v) + "]"
