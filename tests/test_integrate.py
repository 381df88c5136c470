"""Convergence order of the fixed-step integrators against closed-form solutions."""

from __future__ import annotations

import itertools
import math

import pytest
import torch

from rlsmc.dynamics.integrate import INTEGRATORS, euler_step, rk4_step

W = 2.0  # harmonic oscillator x'' = -W² x
T = 2.0


def integrate(step, fn, x0: torch.Tensor, steps: int, t_end: float = T) -> torch.Tensor:
    h = t_end / steps
    x = x0
    for j in range(steps):
        x = step(fn, torch.tensor(j * h, dtype=torch.float64), x, h)
    return x


def oscillator(t, x):
    return torch.stack([x[..., 1], -(W**2) * x[..., 0]], dim=-1)


def oscillator_exact(x0: torch.Tensor, t: float) -> torch.Tensor:
    c, s = math.cos(W * t), math.sin(W * t)
    return torch.stack(
        [c * x0[..., 0] + s / W * x0[..., 1], -W * s * x0[..., 0] + c * x0[..., 1]], dim=-1
    )


def observed_order(errors: list[float]) -> list[float]:
    """log2 of successive error ratios when h is halved each time."""
    return [math.log2(a / b) for a, b in itertools.pairwise(errors)]


@pytest.mark.parametrize(
    ("step", "expected", "steps"),
    [(rk4_step, 4.0, (20, 40, 80)), (euler_step, 1.0, (400, 800, 1600))],
    ids=["rk4", "euler"],
)
def test_oscillator_global_order(step, expected, steps):
    x0 = torch.tensor([[1.0, 0.5], [-0.3, 2.0]], dtype=torch.float64)  # a batch of two
    exact = oscillator_exact(x0, T)
    errors = [(integrate(step, oscillator, x0, n) - exact).abs().max().item() for n in steps]
    for order in observed_order(errors):
        assert expected - 0.2 <= order <= expected + 0.2, (errors, order)


def test_rk4_matrix_exponential_order():
    """x' = A x (3 states, complex eigenvalues) against x(T) = expm(A T) x0."""
    A = torch.tensor([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-2.0, -3.0, -1.5]], dtype=torch.float64)
    x0 = torch.tensor([1.0, -1.0, 0.5], dtype=torch.float64)
    exact = torch.linalg.matrix_exp(A * T) @ x0

    def fn(t, x):
        return x @ A.T

    errors = [(integrate(rk4_step, fn, x0, n) - exact).abs().max().item() for n in (20, 40, 80)]
    for order in observed_order(errors):
        assert 3.8 <= order <= 4.2, (errors, order)


def test_rk4_uses_the_time_argument():
    """x' = cos(3t) (explicitly time-varying): x(T) = sin(3T)/3, still 4th order."""
    x0 = torch.zeros(1, dtype=torch.float64)

    def fn(t, x):
        return torch.cos(3 * t) * torch.ones_like(x)

    exact = math.sin(3 * T) / 3
    errors = [abs(integrate(rk4_step, fn, x0, n).item() - exact) for n in (10, 20, 40)]
    for order in observed_order(errors):
        assert 3.8 <= order <= 4.2, (errors, order)


def test_registry():
    assert INTEGRATORS == {"rk4": rk4_step, "euler": euler_step}
