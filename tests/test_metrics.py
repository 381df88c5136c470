"""control_metrics against hand-computed cases."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rlsmc.metrics import control_metrics, rms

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
