"""Aggregates over seeds as the field reports them (Agarwal et al. 2021, *Deep RL at the Edge of
the Statistical Precipice*; the `rliable` package): the interquartile mean (IQM: the mean of the
middle 50 % of the runs, scipy's 25 % trimmed mean, which cuts ⌊n/4⌋ runs at each end) with a
95 % percentile confidence interval from rliable's stratified bootstrap over runs.

The bootstrap is reproducible: rliable's StratifiedBootstrap draws its resampling indices from
numpy's global RNG (np.random.choice; the random_state it is given is not used for them), so
every interval is computed with the global RNG seeded with BOOTSTRAP_SEED, which is restored
afterwards. A bootstrap replication computes the same statistic as rliable's
metrics.aggregate_iqm, without scipy's per-call argument handling (20× faster; equal values:
tests/test_aggregate.py).
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterator, Sequence

import numpy as np
from rliable import library as rly
from rliable import metrics

BOOTSTRAP_REPS = 2000  # bootstrap replications of every interval
BOOTSTRAP_SEED = 0
CONFIDENCE = 0.95


@contextlib.contextmanager
def seeded_global_rng(seed: int) -> Iterator[None]:
    """numpy's global RNG seeded with `seed` inside, as it was outside."""
    state = np.random.get_state()
    np.random.seed(seed)
    try:
        yield
    finally:
        np.random.set_state(state)


def trimmed_mean(scores: np.ndarray, axis: int = 0) -> np.ndarray:
    """The 25 % trimmed mean along `axis` (= metrics.aggregate_iqm on each slice)."""
    s = np.sort(scores, axis=axis)
    n = s.shape[axis]
    cut = int(0.25 * n)
    return np.take(s, range(cut, n - cut), axis=axis).mean(axis=axis)


def iqm(values: Sequence[float]) -> float:
    """rliable's IQM of the values (NaN for none)."""
    if len(values) == 0:
        return math.nan
    return float(metrics.aggregate_iqm(np.asarray(values, dtype=float)))


def iqm_ci(
    values: Sequence[float], reps: int = BOOTSTRAP_REPS, seed: int = BOOTSTRAP_SEED
) -> tuple[float, float, float]:
    """(IQM, low, high): the IQM and its CONFIDENCE percentile interval from `reps` stratified
    bootstrap replications over the runs; the interval is NaN for fewer than two runs or
    reps = 0."""
    point = iqm(values)
    if len(values) < 2 or reps <= 0:
        return point, math.nan, math.nan
    scores = np.asarray(values, dtype=float)[:, None]  # runs × tasks (one task)
    with seeded_global_rng(seed):
        _, interval = rly.get_interval_estimates(
            {"x": scores},
            lambda s: trimmed_mean(s, axis=0),  # [1]: the IQM of the one task
            reps=reps,
            confidence_interval_size=CONFIDENCE,
        )
    low, high = interval["x"][:, 0]
    return point, float(low), float(high)


CURVE_STATS = ("iqm", "median")


def curve_ci(
    scores: np.ndarray, stat: str = "iqm", reps: int = BOOTSTRAP_REPS, seed: int = BOOTSTRAP_SEED
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per point of a curve: (stat, low, high) over the runs of `scores` [runs, points], stat
    the IQM or the median, the interval pointwise (rliable's stratified bootstrap resamples the
    runs at every point independently); NaN intervals for fewer than two runs or reps = 0."""
    if stat not in CURVE_STATS:
        raise ValueError(f"stat={stat!r}: must be one of {', '.join(CURVE_STATS)}")
    scores = np.asarray(scores, dtype=float)
    columns = [scores[:, j] for j in range(scores.shape[1])]
    if stat == "iqm":
        point = np.array([iqm(c) for c in columns])
    else:
        point = np.median(scores, axis=0)

    def replicate(resample: np.ndarray) -> np.ndarray:  # [runs, 1, points] -> [points]
        if stat == "iqm":
            return trimmed_mean(resample[:, 0, :], axis=0)
        return np.median(resample[:, 0, :], axis=0)

    nan = np.full_like(point, math.nan)
    if scores.shape[0] < 2 or reps <= 0:
        return point, nan, nan
    with seeded_global_rng(seed):
        _, interval = rly.get_interval_estimates(
            {"x": scores[:, None, :]},  # runs × tasks (one) × points
            replicate,
            reps=reps,
            confidence_interval_size=CONFIDENCE,
        )
    return point, interval["x"][0], interval["x"][1]
