"""IQM and its stratified-bootstrap interval (rlsmc/reporting/aggregate.py): by hand, against
rliable's own aggregate_iqm and a numpy bootstrap of our own, and by the interval's properties."""

from __future__ import annotations

import math

import numpy as np
import pytest
from rliable import metrics

from rlsmc.reporting.aggregate import curve_ci, iqm, iqm_ci, trimmed_mean


def test_iqm_by_hand():
    assert iqm(range(1, 9)) == pytest.approx(4.5)  # the middle 50 %: 3, 4, 5, 6
    assert iqm([5.0, 1.0, 4.0, 2.0, 3.0]) == pytest.approx(3.0)  # ⌊5/4⌋ = 1 cut: 2, 3, 4
    assert iqm([10.0, 0.0, 1.0, 2.0]) == pytest.approx(1.5)  # 1 cut each end: 1, 2
    assert iqm([1.0, 100.0, 2.0]) == pytest.approx(103 / 3)  # ⌊3/4⌋ = 0: the mean
    assert iqm([7.0]) == 7.0 and math.isnan(iqm([]))


def test_fast_replication_statistic_is_rliables_iqm():
    rng = np.random.default_rng(0)
    for n in range(1, 13):
        x = rng.lognormal(size=(n, 1))
        assert trimmed_mean(x)[0] == pytest.approx(metrics.aggregate_iqm(x), rel=1e-13)
    curve = rng.normal(size=(7, 5))
    expected = [metrics.aggregate_iqm(curve[:, j]) for j in range(5)]
    np.testing.assert_allclose(trimmed_mean(curve, axis=0), expected, rtol=1e-13)


def numpy_bootstrap(values, reps, seed=0):
    """Our own: the global RNG seeded, n runs drawn with replacement per replication, the IQM
    as the sorted middle's mean, the 2.5 and 97.5 percentiles."""
    x = np.asarray(values, dtype=float)
    n, cut = len(x), len(x) // 4
    np.random.seed(seed)
    stats = [np.sort(x[np.random.choice(n, n)])[cut : n - cut].mean() for _ in range(reps)]
    return np.percentile(stats, [2.5, 97.5])


@pytest.mark.parametrize("values", [[0.1, 0.5, 0.2, 3.0, 0.7], list(range(1, 9)), [1.0, 2.0]])
def test_interval_is_a_plain_numpy_bootstrap(values):
    point, low, high = iqm_ci(values, reps=500)
    assert point == pytest.approx(iqm(values))
    assert [low, high] == pytest.approx(numpy_bootstrap(values, 500), rel=1e-12)
    assert low <= point <= high


def test_interval_properties():
    base = [0.3, 1.2, 0.8, 2.5, 0.1, 0.9, 1.7, 0.4]
    _, low, high = iqm_ci(base, reps=1000)
    _, low4, high4 = iqm_ci(base * 4, reps=1000)  # the same spread, four times the runs
    assert high4 - low4 < 0.7 * (high - low)
    assert iqm_ci([2.5] * 6, reps=200) == (2.5, 2.5, 2.5)  # all equal: zero width
    single = iqm_ci([4.0])
    assert single[0] == 4.0 and math.isnan(single[1]) and math.isnan(single[2])
    assert math.isnan(iqm_ci([1.0, 2.0], reps=0)[1])


def test_interval_reproducible_and_global_rng_kept():
    np.random.seed(99)
    before = np.random.get_state()[1].copy()
    first = iqm_ci([0.1, 0.5, 0.2, 3.0, 0.7], reps=300)
    assert (np.random.get_state()[1] == before).all()
    np.random.seed(5)
    assert iqm_ci([0.1, 0.5, 0.2, 3.0, 0.7], reps=300) == first


def test_curve_interval_pointwise():
    rng = np.random.default_rng(1)
    scores = rng.normal(size=(5, 4))
    scores[:, 3] = 1.25  # an all-equal point: zero width
    point, low, high = curve_ci(scores, reps=300)
    np.testing.assert_allclose(point, [iqm(scores[:, j]) for j in range(4)])
    assert (low <= point + 1e-12).all() and (point <= high + 1e-12).all()
    assert low[3] == high[3] == 1.25
    assert (high[:3] - low[:3] > 0).all()
    med, mlow, mhigh = curve_ci(scores, "median", reps=300)
    np.testing.assert_allclose(med, np.median(scores, axis=0))
    assert (mlow <= med + 1e-12).all() and (med <= mhigh + 1e-12).all() and mlow[3] == 1.25
    one = curve_ci(scores[:1], reps=300)
    np.testing.assert_allclose(one[0], scores[0])
    assert np.isnan(one[1]).all() and np.isnan(one[2]).all()
