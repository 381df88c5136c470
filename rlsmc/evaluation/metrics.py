"""Control metrics of one sampled trajectory (definitions in docs/metrics.md).

Samples k = 0..N at t_k = k·ts. Error-based integrals use samples 1..N (the state the controller
produced; sample 0 is the initial condition) with the rectangle rule; control-based sums use the
controls applied over samples 0..N-1. Peaks, settling and reaching times look at samples 0..N.
"""

from __future__ import annotations

import numpy as np

# A diverged trajectory (env.divergence_bound large enough to let it grow) overflows in its
# squares and sums: its metrics are inf/nan by value, and numpy's RuntimeWarnings are noise.
quiet = np.errstate(over="ignore", invalid="ignore")


@quiet
def rms(x: np.ndarray, axis: int = 0) -> np.ndarray:
    return np.sqrt(np.mean(np.square(x), axis=axis))


@quiet
def integrals(t: np.ndarray, x: np.ndarray, ts: float) -> tuple[np.ndarray, ...]:
    """(IAE, ISE, ITAE) of x over samples 1..N by the rectangle rule: ts·Σ|x|, ts·Σx², ts·Σt|x|."""
    x, tt = x[1:], t[1:].reshape(-1, *([1] * (x.ndim - 1)))
    return (
        ts * np.abs(x).sum(0),
        ts * np.square(x).sum(0),
        ts * (tt * np.abs(x)).sum(0),
    )


def settling_time(t: np.ndarray, x: np.ndarray, delta: float) -> float | None:
    """First t_k after which |x| stays <= delta through t_N; None if |x_N| > delta."""
    outside = np.abs(x) > delta
    if not outside.any():
        return float(t[0])
    last = int(np.flatnonzero(outside)[-1])
    return None if last == len(x) - 1 else float(t[last + 1])


def reaching_time(t: np.ndarray, s: np.ndarray, band: float) -> float | None:
    """First t_k with |s_k| <= band; None if never."""
    inside = np.flatnonzero(np.abs(s) <= band)
    return float(t[inside[0]]) if len(inside) else None


def sign_flips(du: np.ndarray) -> int:
    """Reversals of direction in the increments du, zero increments skipped."""
    nonzero = np.sign(du[du != 0])
    return int(np.count_nonzero(nonzero[1:] != nonzero[:-1]))


@quiet
def control_metrics(
    t: np.ndarray,
    e: np.ndarray,
    track: np.ndarray,
    u: np.ndarray,
    reward: np.ndarray,
    ts: float,
) -> dict[str, float | list[float]]:
    """t [N+1], e [N+1, n], track = x1 − y [N+1], u [N+1] (row N: next control), reward [N]."""
    e1 = e[1:, 0]
    du = np.diff(u[: len(reward) + 1])
    return {
        "rms_e": rms(e[1:]).tolist(),
        "rms_track": float(rms(track[1:])),
        "iae_e1": float(ts * np.abs(e1).sum()),
        "ise_e1": float(ts * np.square(e1).sum()),
        "itae_e1": float(ts * (t[1:] * np.abs(e1)).sum()),
        "max_abs_e1": float(np.abs(e[:, 0]).max()),
        "tv_u": float(np.abs(du).sum()),
        "effort_u": float(ts * np.square(u[: len(reward)]).sum()),
        "return": float(reward.sum()),
    }


@quiet
def full_metrics(
    t: np.ndarray,
    e: np.ndarray,
    track: np.ndarray,
    u: np.ndarray,
    reward: np.ndarray,
    ts: float,
    sigma: np.ndarray,
    settle_delta: float,
    reach_band: float,
) -> dict[str, float | int | list[float] | None]:
    """control_metrics plus every component's integrals and peak, the tracking error's, settling
    time (|·| <= settle_delta), reaching time of σ = Σ a_i e_i [N+1] (|σ| <= reach_band) and the
    sign flips of Δu. A time that never happens within the horizon is None."""
    out: dict[str, float | int | list[float] | None] = dict(
        control_metrics(t, e, track, u, reward, ts)
    )
    iae_e, ise_e, itae_e = integrals(t, e, ts)
    iae_tr, ise_tr, itae_tr = integrals(t, track, ts)
    out.update(
        iae_e=iae_e.tolist(),
        ise_e=ise_e.tolist(),
        itae_e=itae_e.tolist(),
        max_abs_e=np.abs(e).max(0).tolist(),
        iae_track=float(iae_tr),
        ise_track=float(ise_tr),
        itae_track=float(itae_tr),
        max_abs_track=float(np.abs(track).max()),
        sign_flips_du=sign_flips(np.diff(u[: len(reward) + 1])),
        settle_delta=float(settle_delta),
        settling_time_e1=settling_time(t, e[:, 0], settle_delta),
        settling_time_track=settling_time(t, track, settle_delta),
        reach_band=float(reach_band),
        reaching_time_sigma=reaching_time(t, sigma, reach_band),
    )
    return out
