"""Fixed-step explicit integrators over batched tensors, the input held over the step."""

from __future__ import annotations

from collections.abc import Callable

from torch import Tensor

Dynamics = Callable[[Tensor, Tensor], Tensor]  # (t, x) -> dx/dt


def rk4_step(fn: Dynamics, t: Tensor, x: Tensor, h: float) -> Tensor:
    """Classical 4th-order Runge-Kutta step of size h (global error O(h^4))."""
    k1 = fn(t, x)
    k2 = fn(t + h / 2, x + (h / 2) * k1)
    k3 = fn(t + h / 2, x + (h / 2) * k2)
    k4 = fn(t + h, x + h * k3)
    return x + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)


def euler_step(fn: Dynamics, t: Tensor, x: Tensor, h: float) -> Tensor:
    """Forward Euler (global error O(h)); a baseline for the order tests."""
    return x + h * fn(t, x)


INTEGRATORS = {"rk4": rk4_step, "euler": euler_step}
