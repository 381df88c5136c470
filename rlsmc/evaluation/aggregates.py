"""Aggregates of a suite's per-case RMS e1 (docs/evaluation.md).

A diverged case counts as RMS e1 = +inf (its held trajectory's value would understate it: a
non-finite action holds the last, possibly small, state). A case fails when it diverged or when
its RMS e1 is above the nominal law's alone on the same case. The selection key of
trainer.keep=best with a selection suite is trainer.selection_key, by default (median, p90):
lower median wins, ties by p90.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np


def percentile(values: Sequence[float], q: float) -> float:
    """The q-th percentile by linear interpolation between order statistics (numpy's default
    rule), with +inf allowed: a position between a finite value and +inf gives +inf."""
    v = np.sort(np.asarray(values, dtype=float))
    if v.size == 0:
        return math.nan
    pos = q / 100 * (v.size - 1)
    lo, hi = math.floor(pos), math.ceil(pos)
    if lo == hi or v[lo] == v[hi]:
        return float(v[lo])
    if math.isinf(v[hi]):
        return math.inf
    return float(v[lo] + (pos - lo) * (v[hi] - v[lo]))


def aggregate(
    rms_e1: Sequence[float],
    diverged: Sequence[bool],
    nominal_rms_e1: Sequence[float],
    nominal_diverged: Sequence[bool],
    threshold: float,
) -> dict:
    """cases, median / p90 / worst RMS e1, the fraction of cases with RMS e1 <= threshold, and
    failures (diverged, or worse than the nominal law on that case) of one set of cases."""
    rms = np.where(np.asarray(diverged, bool), math.inf, np.asarray(rms_e1, float))
    nominal = np.where(
        np.asarray(nominal_diverged, bool), math.inf, np.asarray(nominal_rms_e1, float)
    )
    dead = np.isinf(rms)
    worse = ~dead & (rms > nominal)
    return {
        "cases": int(rms.size),
        "median_rms_e1": percentile(rms, 50),
        "p90_rms_e1": percentile(rms, 90),
        "worst_rms_e1": float(rms.max()) if rms.size else math.nan,
        "frac_below_threshold": float(np.mean(rms <= threshold)) if rms.size else math.nan,
        "failures": int(np.count_nonzero(dead | worse)),
        "diverged": int(np.count_nonzero(dead)),
        "worse_than_nominal": int(np.count_nonzero(worse)),
    }


# lower is better; the last is over groups (selection_aggregates), the others over all cases
SELECTION_KEYS = ("median_rms_e1", "p90_rms_e1", "worst_rms_e1", "mean_group_median_rms_e1")
DEFAULT_SELECTION_KEY = ("median_rms_e1", "p90_rms_e1")


def selection_aggregates(aggregates: dict) -> dict:
    """A suite report's overall aggregates with `mean_group_median_rms_e1`: the mean over the
    suite's groups of each group's median RMS e1, so that every group weighs the same whatever
    its number of cases (a suite of one group: its median). `aggregates`: {"overall": …,
    <group>: …} as a suite report holds them."""
    medians = [a["median_rms_e1"] for g, a in aggregates.items() if g != "overall"]
    mean = float(np.mean(medians)) if medians else aggregates["overall"]["median_rms_e1"]
    return {**aggregates["overall"], "mean_group_median_rms_e1": mean}


def selection_key(agg: dict, names: Sequence[str] = DEFAULT_SELECTION_KEY) -> tuple[float, ...]:
    """The aggregates `names` (compared in order: the first decides, ties by the next) of the
    overall aggregates (selection_aggregates' for a group key); NaN never wins (it compares as
    +inf)."""
    return tuple(math.inf if not (x := agg[n]) == x else float(x) for n in names)
