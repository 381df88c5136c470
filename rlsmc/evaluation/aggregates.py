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


SELECTION_KEYS = ("median_rms_e1", "p90_rms_e1", "worst_rms_e1")  # lower is better
DEFAULT_SELECTION_KEY = ("median_rms_e1", "p90_rms_e1")


def selection_key(agg: dict, names: Sequence[str] = DEFAULT_SELECTION_KEY) -> tuple[float, ...]:
    """The aggregates `names` (compared in order: the first decides, ties by the next) of the
    overall aggregates; NaN never wins (it compares as +inf)."""
    return tuple(math.inf if not (x := agg[n]) == x else float(x) for n in names)
