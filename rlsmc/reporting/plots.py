"""The paper's figures from rollouts (matplotlib, headless)."""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from torch import Tensor


def closed_loop_figure(learned: dict[str, Tensor], nominal: dict[str, Tensor], title: str):
    """Paper Fig. 4/6: original states with the reference, û and u1; simplified states; the
    error with the learned term and with the nominal law alone."""
    lt = {k: v[0].numpy() for k, v in learned.items()}
    nt = {k: v[0].numpy() for k, v in nominal.items()}
    t, n = lt["t"], lt["x"].shape[-1]
    fig, axes = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
    # fixed margins: tight_layout measured every text box and cost half of the figure's time
    # (it is drawn at every evaluation of every agent)
    fig.subplots_adjust(left=0.09, right=0.98, bottom=0.06, top=0.965, hspace=0.22)
    ax = axes[0]
    for i in range(n):
        ax.plot(t, lt["x"][:, i], label=f"$x_{i + 1}$")
    ax.plot(t, lt["ref"], "k--", label="$x_1^{ref}$")
    ax.plot(t, lt["u_hat"], label=r"$\hat u(t, x)$", alpha=0.7)
    ax.plot(t, lt["u1"], label="$u_1$", alpha=0.7)
    ax.set_title(title)
    ax.legend(loc="upper right", fontsize=8, ncol=3)
    ax = axes[1]
    for i in range(n):
        ax.plot(t, lt["x_hat"][:, i], label=rf"$\hat x_{i + 1}$")
    ax.plot(t, lt["ref"], "k--", label="$x_1^{ref}$")
    ax.set_title("simplified closed loop")
    ax.legend(loc="upper right", fontsize=8, ncol=3)
    ax = axes[2]
    for i in range(n):
        ax.plot(t, lt["e"][:, i], label=f"$e_{i + 1}$ (with $u_1$)")
        ax.plot(t, nt["e"][:, i], "--", label=f"$e_{i + 1}$ (nominal only)")
    ax.set_title("error system")
    ax.set_xlabel("t [s]")
    ax.legend(loc="upper right", fontsize=8, ncol=2)
    return fig


def returns_figure(returns: Sequence[Sequence[float]], labels: Sequence[str] | None = None):
    """Paper Fig. 5: return per episode; several runs give a mean ± std band."""
    fig, ax = plt.subplots(figsize=(7, 3.5))
    if len(returns) == 1:
        ax.plot(np.arange(1, len(returns[0]) + 1), returns[0])
    else:
        length = min(len(r) for r in returns)
        arr = np.array([r[:length] for r in returns])
        mean, std = arr.mean(0), arr.std(0)
        ep = np.arange(1, length + 1)
        ax.plot(ep, mean, label=f"mean over {len(returns)} runs")
        ax.fill_between(ep, mean - std, mean + std, alpha=0.3, label="± std")
        ax.legend()
    ax.set_xlabel("episode")
    ax.set_ylabel("return $G_0$")
    ax.set_yscale("symlog")
    fig.tight_layout()
    return fig


def robustness_map_figure(x1: np.ndarray, x2: np.ndarray, values: np.ndarray, title: str):
    """RMS e1 over a grid of initial conditions (x1, x2); log colours when the range is wide."""
    from matplotlib.colors import LogNorm

    fig, ax = plt.subplots(figsize=(5.5, 4.5))
    finite = values[np.isfinite(values)]
    wide = finite.size and finite.min() > 0 and finite.max() / finite.min() > 100
    norm = LogNorm(finite.min(), finite.max()) if wide else None
    mesh = ax.pcolormesh(x1, x2, np.ma.masked_invalid(values), shading="nearest", norm=norm)
    fig.colorbar(mesh, ax=ax, label="RMS $e_1$")
    ax.set_xlabel("$x_1(0)$")
    ax.set_ylabel("$x_2(0)$")
    ax.set_title(title)
    fig.tight_layout()
    return fig


def mismatch_figure(scales: Sequence[float], values: dict[str, Sequence[float]], title: str):
    """RMS e1 against the mismatch scale (0: the model is the truth, 1: the paper's plant)."""
    fig, ax = plt.subplots(figsize=(6, 3.5))
    for name, v in values.items():
        ax.plot(scales, v, "o-", label=name)
    ax.axvline(1.0, color="k", lw=0.8, ls=":")
    ax.set_xlabel("mismatch scale s (truth = model + s·(paper − model))")
    ax.set_ylabel("RMS $e_1$")
    if all(x > 0 for v in values.values() for x in v if np.isfinite(x)):
        ax.set_yscale("log")
    ax.set_title(title)
    ax.legend()
    fig.tight_layout()
    return fig
