"""Control metrics of one sampled trajectory (definitions in docs/metrics.md).

Samples k = 0..N at t_k = k·ts. Error-based integrals use samples 1..N (the state the controller
produced; sample 0 is the initial condition) with the rectangle rule; control-based sums use the
controls applied over samples 0..N-1.
"""

from __future__ import annotations

import numpy as np


def rms(x: np.ndarray, axis: int = 0) -> np.ndarray:
    return np.sqrt(np.mean(np.square(x), axis=axis))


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
