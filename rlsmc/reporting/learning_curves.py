"""scripts/curves.py's job: the validation aggregate against training progress, over seeds.

Each run's TensorBoard scalars (<run>/tb) of one tag — by default
`eval/validation/median_rms_e1`, and `eval/train_start/rms_e1` for a run that does not log it —
against env steps (the logged step) or episodes (how many `train/episode_return` events were
logged up to that step). Runs are grouped into configurations as report.py does; per
configuration the runs' evaluations are put on one grid (every x any run evaluated at, from the
last run's first evaluation to the first run's last; a run's value at x is its latest
evaluation at or before x) and drawn as the IQM (or median) line with a pointwise 95 %
stratified-bootstrap band over the runs (rlsmc/reporting/aggregate.py).
"""

from __future__ import annotations

import argparse
import dataclasses
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from rlsmc.reporting.aggregate import BOOTSTRAP_REPS, CONFIDENCE, CURVE_STATS, curve_ci
from rlsmc.reporting.runs import configuration, job_dirs
from rlsmc.runtime.errors import usage_error
from rlsmc.runtime.io import atomic_open

TAGS = ("eval/validation/median_rms_e1", "eval/train_start/rms_e1")  # preferred, fallback
EPISODE_TAG = "train/episode_return"
AXES = ("steps", "episodes")


@dataclasses.dataclass
class Curve:
    run: Path
    tag: str
    x: np.ndarray
    y: np.ndarray


def read_scalars(run: Path) -> dict[str, list[tuple[int, float]]]:
    """Every scalar tag of <run>/tb as (step, value) lists, in step order."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    acc = EventAccumulator(str(run / "tb"), size_guidance={"scalars": 0})  # 0: keep all
    acc.Reload()
    return {
        tag: sorted((e.step, e.value) for e in acc.Scalars(tag)) for tag in acc.Tags()["scalars"]
    }


def run_curve(run: Path, tags: Sequence[str] = TAGS, axis: str = "steps") -> Curve | None:
    """The first of `tags` that the run logged, against `axis`; None if it logged none."""
    scalars = read_scalars(run)
    tag = next((t for t in tags if scalars.get(t)), None)
    if tag is None:
        return None
    steps = np.array([s for s, _ in scalars[tag]], dtype=float)
    y = np.array([v for _, v in scalars[tag]], dtype=float)
    if axis == "episodes":
        ends = np.array([s for s, _ in scalars.get(EPISODE_TAG, [])], dtype=float)
        steps = np.searchsorted(ends, steps, side="right").astype(float)  # episodes by then
    return Curve(run, tag, steps, y)


def on_grid(curves: Sequence[Curve]) -> tuple[np.ndarray, np.ndarray]:
    """(grid [points], scores [runs, points]): every run's latest value at or before each x of
    the grid, the union of the runs' x from the last first evaluation to the first last one."""
    lo = max(c.x[0] for c in curves)
    hi = min(c.x[-1] for c in curves)
    grid = np.unique(np.concatenate([c.x for c in curves]))
    grid = grid[(grid >= lo) & (grid <= hi)]
    scores = np.stack([c.y[np.searchsorted(c.x, grid, side="right") - 1] for c in curves])
    return grid, scores


def group_curves(
    paths: Sequence[Path], tags: Sequence[str] = TAGS, axis: str = "steps"
) -> dict[str, list[Curve]]:
    """Per configuration (report.py's label, in order of first appearance) the runs' curves;
    runs without tb/ or without any of the tags are left out."""
    groups: dict[str, list[Curve]] = {}
    for job in job_dirs(paths):
        if not (job / "tb").is_dir():
            continue
        curve = run_curve(job, tags, axis)
        if curve is not None:
            groups.setdefault(configuration(job)[1], []).append(curve)
    return groups


def curves_figure(
    groups: dict[str, list[Curve]],
    axis: str = "steps",
    stat: str = "iqm",
    reps: int = BOOTSTRAP_REPS,
    log_y: bool = False,
):
    """One line (stat over the runs) with its bootstrap band per configuration."""
    fig, ax = plt.subplots(figsize=(7.5, 4))
    used: list[str] = []
    for label, curves in groups.items():
        grid, scores = on_grid(curves)
        if grid.size == 0:
            continue
        center, low, high = curve_ci(scores, stat, reps)
        runs = f"{len(curves)} run{'s' if len(curves) > 1 else ''}"
        (line,) = ax.plot(grid, center, marker=".", markersize=3, label=f"{label} ({runs})")
        if np.isfinite(low).all():
            ax.fill_between(grid, low, high, color=line.get_color(), alpha=0.25, linewidth=0)
        used += [tag for tag in dict.fromkeys(c.tag for c in curves) if tag not in used]
    ax.set_xlabel("env steps" if axis == "steps" else "episodes")
    ax.set_ylabel(" | ".join(used))
    name = "IQM" if stat == "iqm" else "median"
    ax.set_title(f"{name} over seeds, {CONFIDENCE:.0%} stratified-bootstrap band", fontsize=10)
    if log_y:
        ax.set_yscale("log")
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def write_curves(
    paths: Sequence[Path],
    out: Path,
    tags: Sequence[str] = TAGS,
    axis: str = "steps",
    stat: str = "iqm",
    reps: int = BOOTSTRAP_REPS,
    log_y: bool = False,
) -> dict[str, list[Curve]]:
    """The figure of the runs under `paths` as a PNG at `out`; returns the curves drawn."""
    groups = group_curves(paths, tags, axis)
    if not groups:
        raise ValueError(f"no run logged any of {', '.join(tags)}")
    fig = curves_figure(groups, axis, stat, reps, log_y)
    with atomic_open(out, "wb") as fh:
        fig.savefig(fh, format="png", dpi=110)
    plt.close(fig)
    return groups


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="scripts/curves.py",
        description="The validation aggregate against env steps or episodes, over seeds (PNG).",
    )
    parser.add_argument("paths", nargs="+", type=Path, help="multirun dir(s) or run dirs")
    parser.add_argument("--out", type=Path, help="the PNG (default <first path>/curves.png)")
    parser.add_argument(
        "--tag", help=f"the scalar (default {TAGS[0]}, else {TAGS[1]} for a run without it)"
    )
    parser.add_argument("--x", choices=AXES, default="steps", help="x-axis (default steps)")
    parser.add_argument("--stat", choices=CURVE_STATS, default="iqm", help="the line")
    parser.add_argument(
        "--reps", type=int, default=BOOTSTRAP_REPS, help="bootstrap replications (0: no band)"
    )
    parser.add_argument("--log-y", action="store_true", help="logarithmic y-axis")
    ns = parser.parse_args(argv)
    missing = [p for p in ns.paths if not p.is_dir()]
    if missing:
        return usage_error(f"{missing[0]}: not a directory")
    if ns.reps < 0:
        return usage_error(f"--reps {ns.reps}: must be an integer >= 0")
    tags = (ns.tag,) if ns.tag else TAGS
    out = ns.out or ns.paths[0] / "curves.png"
    try:
        write_curves(ns.paths, out, tags, ns.x, ns.stat, ns.reps, ns.log_y)
    except ValueError as err:
        return usage_error(f"{' '.join(map(str, ns.paths))}: {err}")
    print(out)
    return 0
