"""control_metrics against hand-computed cases."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from rlsmc.evaluation.metrics import control_metrics, full_metrics, rms, sign_flips

TS = 0.1
N = 100  # samples 1..N after the initial one; T = N·ts = 10 s
T_END = N * TS
t = np.arange(N + 1) * TS


def metrics(e, track=None, u=None, reward=None):
    e = np.asarray(e, dtype=float)
    if e.ndim == 1:
        e = e[:, None]
    return control_metrics(
        t=t,
        e=e,
        track=np.zeros(N + 1) if track is None else track,
        u=np.zeros(N + 1) if u is None else u,
        reward=np.zeros(N) if reward is None else reward,
        ts=TS,
    )


def test_rms_of_a_sinusoid_over_whole_periods():
    """e1 = A sin ωt, e2 = A cos ωt with five whole periods in samples 1..N: RMS = A/√2 (the
    discrete mean of sin² over equally spaced samples of whole periods is exactly 1/2)."""
    A, omega = 1.7, 2 * math.pi * 5 / T_END  # period 2 s: quarter periods on the grid
    e = np.stack([A * np.sin(omega * t), A * np.cos(omega * t)], axis=-1)
    m = metrics(e, track=0.4 * np.sin(omega * t))
    assert m["rms_e"] == pytest.approx([A / math.sqrt(2)] * 2, abs=1e-12)
    assert m["rms_track"] == pytest.approx(0.4 / math.sqrt(2), abs=1e-12)
    assert m["ise_e1"] == pytest.approx(A**2 * T_END / 2, abs=1e-12)  # ts·N·A²/2
    # Each half-period (1 s) holds M = 10 samples, symmetric about its midpoint m_j = j + 1/2,
    # with Σ_{i=1}^{M-1} sin(iπ/M) = cot(π/2M). So IAE = A·ts·10·cot(π/20) and
    # ITAE = A·ts·cot(π/20)·Σ_j m_j (Σ_j m_j = 50); both near ∫|e1| = 2AT/π, ∫t|e1| = AT²/π.
    half_sum = 1 / math.tan(math.pi / 20)
    assert m["iae_e1"] == pytest.approx(A * TS * 10 * half_sum, rel=1e-12)
    assert m["itae_e1"] == pytest.approx(A * TS * half_sum * 50, rel=1e-12)
    assert m["iae_e1"] == pytest.approx(2 * A * T_END / math.pi, rel=1e-2)
    assert m["itae_e1"] == pytest.approx(A * T_END**2 / math.pi, rel=1e-2)
    assert m["max_abs_e1"] == pytest.approx(A, rel=1e-12)  # sin hits ±1 at quarter periods


def test_sample_zero_counts_only_in_the_peak():
    e1 = np.full(N + 1, 0.5)
    e1[0] = 5.0  # the initial condition, not the controller's doing
    m = metrics(e1)
    assert m["rms_e"] == pytest.approx([0.5])
    assert m["iae_e1"] == pytest.approx(TS * N * 0.5)
    assert m["itae_e1"] == pytest.approx(0.5 * TS * TS * N * (N + 1) / 2)  # ts·Σ k·ts·0.5
    assert m["max_abs_e1"] == 5.0


def test_chattering_control():
    """u alternating ±1 (u_k = (−1)^k): N jumps of 2 between the N + 1 rows, effort ts·N."""
    u = (-1.0) ** np.arange(N + 1)
    m = metrics(np.zeros(N + 1), u=u)
    assert m["tv_u"] == pytest.approx(2 * N)
    assert m["effort_u"] == pytest.approx(TS * N)


@pytest.mark.parametrize(
    ("u", "tv", "effort"),
    [
        (np.full(N + 1, 3.0), 0.0, TS * N * 9.0),
        (np.arange(N + 1, dtype=float), float(N), TS * (N - 1) * N * (2 * N - 1) / 6),
    ],
    ids=["constant", "ramp"],
)
def test_smooth_controls(u, tv, effort):
    m = metrics(np.zeros(N + 1), u=u)
    assert m["tv_u"] == pytest.approx(tv)
    assert m["effort_u"] == pytest.approx(effort)  # Σ_{k<N} u_k², the applied controls


def test_return_is_the_sum_of_rewards():
    reward = -np.linspace(0.0, 1.0, N)
    assert metrics(np.zeros(N + 1), reward=reward)["return"] == pytest.approx(-N / 2)


def test_zero_error_and_types():
    m = metrics(np.zeros((N + 1, 2)))
    assert m["rms_e"] == [0.0, 0.0] and m["iae_e1"] == 0.0 and m["max_abs_e1"] == 0.0
    assert all(isinstance(v, float) for k, v in m.items() if k != "rms_e")
    assert rms(np.array([3.0, -4.0])) == pytest.approx(math.sqrt(12.5))


# -- full_metrics: every component, the tracking error, times, sign flips -------------------------


def full(e, track=None, u=None, sigma=None, delta=0.05, band=0.05):
    e = np.asarray(e, dtype=float)
    if e.ndim == 1:
        e = e[:, None]
    return full_metrics(
        t=t,
        e=e,
        track=np.zeros(N + 1) if track is None else track,
        u=np.zeros(N + 1) if u is None else u,
        reward=np.zeros(N),
        ts=TS,
        sigma=np.zeros(N + 1) if sigma is None else sigma,
        settle_delta=delta,
        reach_band=band,
    )


def test_full_metrics_keep_every_control_metric():
    e = np.stack([np.sin(t), 0.5 * np.cos(t)], axis=-1)
    u = np.cos(3 * t)
    m = full(e, track=0.2 * t, u=u)
    base = metrics(e, track=0.2 * t, u=u)
    assert {k: m[k] for k in base} == base


def test_integrals_of_every_component_and_of_the_tracking_error():
    """e = (A sin ωt, A cos ωt), track = B sin ωt over five whole periods of 20 samples
    (ωt_k = πk/10). |sin| and |cos| on the grid have period 10 and Σ_{m=0}^{9} of either is
    Σ_{i=1}^{9} sin(iπ/10) = cot(π/20), so IAE = A·ts·10·cot(π/20) for both and ISE = ts·N·A²/2.
    ITAE = ts²·Σ_{k=1}^{N} k·c_k with c_{N−k} = c_k (N = 100 is a multiple of the period), so
    Σ_{k<N} k c_k = (N/2)·Σ_{k<N} c_k: for sin (c_N = 0) ts²·500·cot(π/20), for cos (c_N = 1)
    ts²·[50·(10 cot(π/20) − 1) + 100] = ts²·(500 cot(π/20) + 50)."""
    A, B, omega = 1.7, 0.4, 2 * math.pi * 5 / T_END
    e = np.stack([A * np.sin(omega * t), A * np.cos(omega * t)], axis=-1)
    m = full(e, track=B * np.sin(omega * t))
    half_sum = 1 / math.tan(math.pi / 20)
    assert m["iae_e"] == pytest.approx([A * TS * 10 * half_sum] * 2, rel=1e-12)
    assert m["ise_e"] == pytest.approx([A**2 * T_END / 2] * 2, rel=1e-12)
    assert m["iae_track"] == pytest.approx(B * TS * 10 * half_sum, rel=1e-12)
    assert m["ise_track"] == pytest.approx(B**2 * T_END / 2, rel=1e-12)
    assert m["itae_track"] == pytest.approx(B * TS * half_sum * 50, rel=1e-12)
    assert m["itae_e"][0] == pytest.approx(A * TS * half_sum * 50, rel=1e-12)
    assert m["itae_e"][1] == pytest.approx(A * TS**2 * (500 * half_sum + 50), rel=1e-12)
    assert m["max_abs_e"] == pytest.approx([A, A], rel=1e-12)
    assert m["max_abs_track"] == pytest.approx(B, rel=1e-12)


def test_tracking_error_peak_includes_the_initial_condition():
    track = np.full(N + 1, 0.1)
    track[0] = -3.0
    m = full(np.zeros(N + 1), track=track)
    assert m["max_abs_track"] == 3.0
    assert m["iae_track"] == pytest.approx(TS * N * 0.1)  # samples 1..N only


def test_settling_time_of_a_decaying_exponential():
    """e1 = e^{−t}: |e1| ≤ δ = 0.05 from t = ln 20 = 2.996 on, so from the first sample at or
    after it, t = 3.0 (e^{−2.9} = 0.055 > δ, e^{−3.0} = 0.0498 ≤ δ)."""
    m = full(np.exp(-t), track=np.exp(-t))
    assert m["settle_delta"] == 0.05
    assert m["settling_time_e1"] == pytest.approx(3.0)
    assert m["settling_time_track"] == pytest.approx(3.0)


def test_settling_time_restarts_after_a_late_excursion():
    e1 = np.exp(-t)
    e1[60] = 0.2  # back outside at t = 6.0: settled only from the next sample
    assert full(e1)["settling_time_e1"] == pytest.approx(6.1)


@pytest.mark.parametrize(
    ("e1", "expected"),
    [(np.zeros(N + 1), 0.0), (np.ones(N + 1), None), (np.r_[np.zeros(N), 1.0], None)],
    ids=["always_inside", "never_inside", "leaves_at_the_end"],
)
def test_settling_time_edge_cases(e1, expected):
    assert full(e1)["settling_time_e1"] == expected


def test_reaching_time_is_the_first_entry_into_the_band():
    """σ = 1 − t: |σ| ≤ 0.15 first at t = 0.9 (|σ| = 0.1; at t = 0.8 it is 0.2), whatever
    happens after; a σ that stays at 1 never reaches."""
    m = full(np.zeros(N + 1), sigma=1 - t, band=0.15)
    assert m["reach_band"] == 0.15
    assert m["reaching_time_sigma"] == pytest.approx(0.9)
    assert full(np.zeros(N + 1), sigma=np.ones(N + 1))["reaching_time_sigma"] is None
    assert full(np.zeros(N + 1), sigma=np.zeros(N + 1))["reaching_time_sigma"] == 0.0


def test_chattering_signal_flips_every_sample():
    """u_k = (−1)^k over the N + 1 rows: N increments of alternating sign ±2, so N − 1 sign
    flips of Δu and TV = 2N (for M rows: M − 2 flips, TV 2(M − 1))."""
    m = full(np.zeros(N + 1), u=(-1.0) ** np.arange(N + 1))
    assert m["sign_flips_du"] == N - 1
    assert m["tv_u"] == pytest.approx(2 * N)


@pytest.mark.parametrize(
    ("u", "flips"),
    [
        (np.arange(N + 1, dtype=float), 0),  # monotone
        (np.full(N + 1, 2.0), 0),  # constant: no increments at all
        (np.sin(np.pi * np.arange(N + 1) / 10), 10),  # one extremum per half-period, 10 in all
        (np.r_[0.0, 1.0, 1.0, 0.0, 0.0, 1.0, np.ones(N - 5)], 2),  # zero increments skipped
    ],
    ids=["ramp", "constant", "smooth_sine", "with_pauses"],
)
def test_sign_flips_of_smooth_and_paused_controls(u, flips):
    assert full(np.zeros(N + 1), u=u)["sign_flips_du"] == flips
    assert sign_flips(np.diff(u)) == flips


def test_full_metrics_types():
    m = full(np.zeros((N + 1, 2)))
    assert isinstance(m["sign_flips_du"], int)
    for key in ("iae_e", "ise_e", "itae_e", "max_abs_e", "rms_e"):
        assert isinstance(m[key], list) and len(m[key]) == 2
    json.dumps(m)  # strict JSON as written to metrics.json
