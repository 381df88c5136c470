"""The plant library: each plant's nominal SMC reaches, slides and tracks on its simplified model,
and the strict-feedback transform of Remark 1 against a case derived by hand."""

from __future__ import annotations

import math

import pytest
import torch

from rlsmc.dynamics.integrate import rk4_step
from rlsmc.dynamics.plants import InvertedPendulum, StrictFeedback
from rlsmc.dynamics.plants.transform import normal_form, to_normal, to_strict
from rlsmc.sim.physics import make_loop, make_physics
from tests.conftest import compose_config

PLANT_EXPS = ["inverted_pendulum", "duffing", "chain3", "strict_feedback"]


def _companion(a: list[float]) -> torch.Tensor:
    """On σ = 0: a_n ê1^(n−1) + … + a_1 ê1 = 0 as ẇ = A w, w = (ê1 … ê1^(n−2))."""
    m = len(a) - 1
    A = torch.zeros(m, m, dtype=torch.float64)
    A[:-1, 1:] = torch.eye(m - 1, dtype=torch.float64)
    A[-1] = -torch.tensor(a[:-1], dtype=torch.float64) / a[-1]
    return A


def _impulse_l1(a: list[float]) -> float:
    """∫|h| of 1/(a_n s^(n−1) + … + a_1): |ê1 − prediction| ≤ sup|σ̂|·∫|h|."""
    A = _companion(a)
    b = torch.zeros(A.shape[0], dtype=torch.float64)
    b[-1] = 1.0 / a[-1]
    dtau = 1e-3
    tau = torch.arange(0.0, 40.0, dtau, dtype=torch.float64)
    h = (torch.linalg.matrix_exp(A * tau[:, None, None]) @ b)[:, 0]
    return float(h.abs().sum() * dtau)


@pytest.mark.parametrize("exp", PLANT_EXPS)
def test_nominal_smc_reaches_slides_and_tracks_on_the_model(exp):
    """Simplified closed loop from x̂0 = (1, 0.5, 0, …): σ̂ falls at μ̂ to the band in |σ̂(0)|/μ̂,
    stays within a few μ̂·h, and ê1 then follows the surface's ODE from the reaching state."""
    cfg = compose_config("train", [f"+exp={exp}"])
    physics = make_physics(cfg)
    loop = make_loop(cfg, physics)
    n, mu, h = loop.order, physics.smc.mu, loop.h
    x0 = torch.zeros(1, n, dtype=torch.float64)
    x0[0, :2] = torch.tensor([1.0, 0.5])
    X = torch.stack([x0, x0], dim=-2)
    t = torch.zeros(1, dtype=torch.float64)
    ts, sig, err = [], [], []
    for _ in range(80):  # 8 s
        ts.append(t.item())
        sig.append(loop.sigma_hat(t, X).item())
        err.append(physics.smc.tracking_error(t, X[:, 1])[0][0].clone())
        t, X = loop.step(t, X, torch.zeros(1, dtype=torch.float64))
    t_, s = torch.tensor(ts, dtype=torch.float64), torch.tensor(sig, dtype=torch.float64)
    e = torch.stack(err)
    assert abs(s[0].item()) > 0.5
    reach = int((s.abs() <= 3 * mu * h).nonzero()[0])
    t_reach = abs(s[0].item()) / mu
    assert t_reach - h <= t_[reach].item() <= t_reach + loop.ts + 2 * h
    assert (s[: reach - 1].diff() * -math.copysign(1, s[0].item()) > 0).all()  # monotone approach
    sup = s[reach:].abs().max().item()
    assert sup <= 3 * mu * h
    a = physics.smc.a.tolist()
    A = _companion(a)
    w0 = e[reach, : n - 1]
    tau = t_[reach:] - t_[reach]
    pred = (torch.linalg.matrix_exp(A * tau[:, None, None]) @ w0)[:, 0]
    assert ((e[reach:, 0] - pred).abs() <= 1.2 * sup * _impulse_l1(a) + 1e-9).all()
    assert e[-10:, 0].abs().max().item() <= 0.05 * e[:, 0].abs().max().item() + 2 * sup


def test_pendulum_is_the_stated_normal_form():
    p = InvertedPendulum(m=2.0, l=0.5, b=0.3, grav=9.81)
    x = torch.tensor([[0.3, -0.7], [math.pi / 2, 0.0]], dtype=torch.float64)
    t = torch.zeros(2, dtype=torch.float64)
    # m l² = 0.5: x2' = 19.62 sin x1 − 0.6 x2 + 2 u
    expected = 19.62 * torch.sin(x[:, 0]) - 0.6 * x[:, 1] + 2.0 * 1.5
    assert torch.allclose(p.dynamics(t, x, torch.full((2,), 1.5))[:, 1], expected, atol=1e-12)


# -- the strict-feedback transform (Remark 1) ---------------------------------------------------


def _by_hand(z: torch.Tensor, p, q, k, c, b):
    """ξ1' = p sin ξ1 + (1 + qξ1²) ξ2, ξ2' = −kξ1 − cξ2 + bu; z = (ξ1, ξ1'), so
    z2 = p sin ξ1 + (1 + qξ1²) ξ2 and z2' = (p cos ξ1 + 2qξ1ξ2) ξ1' + (1 + qξ1²) ξ2'."""
    z1, z2 = z[..., 0], z[..., 1]
    xi2 = (z2 - p * torch.sin(z1)) / (1 + q * z1**2)
    f = (p * torch.cos(z1) + 2 * q * z1 * xi2) * z2 + (1 + q * z1**2) * (-k * z1 - c * xi2)
    return xi2, f, b * (1 + q * z1**2)


def test_strict_feedback_transform_matches_the_hand_derivation():
    params = dict(p=0.8, q=0.6, k=2.0, c=0.7, b=1.3)
    plant = StrictFeedback(**params)
    g = torch.Generator().manual_seed(1)
    z = 2 * torch.randn(64, 2, generator=g, dtype=torch.float64)
    t = torch.zeros(64, dtype=torch.float64)
    xi2, f, gain = _by_hand(z, **params)
    xi = plant.to_strict(t, z)
    assert torch.allclose(xi[:, 0], z[:, 0], atol=0) and torch.allclose(xi[:, 1], xi2, atol=1e-12)
    assert torch.allclose(plant.to_normal(t, xi), z, atol=1e-12)
    assert torch.allclose(plant.f(t, z), f, atol=1e-11)
    assert torch.allclose(plant.g(t, z), gain, atol=1e-12)


def _third_order():
    """A time-varying third-order strict-feedback system (no closed form needed below)."""
    fs = (
        lambda t, x: -x[..., 0] + 0.3 * torch.sin(t) * x[..., 0] ** 2,
        lambda t, x: x[..., 0] * x[..., 1],
        lambda t, x: -x[..., 2] - torch.sin(x[..., 0]),
    )
    gs = (
        lambda t, x: 1.0 + 0.5 * torch.cos(x[..., 0]) ** 2,
        lambda t, x: 2.0 + torch.tanh(x[..., 1]),
        lambda t, x: 1.5 + 0.2 * torch.sin(t) * x.new_ones(()),
    )
    return fs, gs


def test_transform_commutes_with_the_flow_on_a_third_order_system():
    """Integrating ξ' and z' = (z2, z3, f + g u) from z(0) = T(ξ(0)) keeps z(t) = T(t, ξ(t))."""
    fs, gs = _third_order()

    def xi_dot(t, xi, u):
        d = [fs[i](t, xi) + gs[i](t, xi) * xi[..., i + 1] for i in range(2)]
        d.append(fs[2](t, xi) + gs[2](t, xi) * u)
        return torch.stack(d, dim=-1)

    def z_dot(t, z, u):
        f, g = normal_form(t, z, fs, gs)
        return torch.cat([z[..., 1:], (f + g * u).unsqueeze(-1)], dim=-1)

    xi = torch.tensor([[0.4, -0.3, 0.2], [-0.5, 0.1, 0.6]], dtype=torch.float64)
    t0 = torch.zeros(2, dtype=torch.float64)
    z = to_normal(t0, xi, fs, gs)
    assert torch.allclose(to_strict(t0, z, fs, gs), xi, atol=1e-12)
    dt = 2e-3
    for k in range(250):
        t = torch.full((2,), k * dt, dtype=torch.float64)
        u = torch.sin(3 * t)  # held over the step on both
        xi = rk4_step(lambda s, y, u=u: xi_dot(s, y, u), t, xi, dt)
        z = rk4_step(lambda s, y, u=u: z_dot(s, y, u), t, z, dt)
    t_end = torch.full((2,), 250 * dt, dtype=torch.float64)
    assert torch.allclose(to_normal(t_end, xi, fs, gs), z, atol=1e-8)
    assert (z - to_normal(t0, xi, fs, gs)).abs().max() > 1e-3  # the time dependence matters
