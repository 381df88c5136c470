"""Uncertainty models (rlsmc/dynamics/uncertainty.py) against closed-form facts."""

from __future__ import annotations

import dataclasses
import math
from typing import ClassVar

import pytest
import torch

from rlsmc.control import NominalSMC, as_coefficients
from rlsmc.dynamics.plants import MassSpringDamper
from rlsmc.dynamics.reference import Constant
from rlsmc.dynamics.uncertainty import Uncertainty, make_uncertainty
from rlsmc.runtime.errors import ConfigError
from rlsmc.sim.coupled import CoupledPlants
from rlsmc.sim.physics import make_loop, make_physics
from rlsmc.training.env import make_env
from tests.conftest import compose_config

F64 = torch.float64


@dataclasses.dataclass
class OpenLoop:
    """A law applying a constant input u to the original plant (no feedback)."""

    u: float = 0.0
    name: ClassVar[str] = "open_loop"
    state_dim: ClassVar[int] = 0

    def initial_state(self, batch, dtype):
        return None

    def __call__(self, t, x, x_hat, u_hat, u_hat_model, u1, z):
        u = torch.full_like(u_hat, self.u)
        return u, u - u_hat, None


def msd_loop(unc: Uncertainty, u: float = 0.0, m=1.0, c=2.0, k=5.0) -> CoupledPlants:
    plant = MassSpringDamper(m=m, c_lin=c, k=k)
    smc = NominalSMC(plant, Constant(0.0), as_coefficients([1.0, 1.0]), 1.0)
    return CoupledPlants(plant, plant, smc, ts=0.1, substeps=10, law=OpenLoop(u), uncertainty=unc)


def run(loop: CoupledPlants, seconds: float, x0=(0.0, 0.0)):
    X = torch.tensor([[list(x0), list(x0)]], dtype=F64)
    t = torch.zeros(1, dtype=F64)
    xs = []
    for _ in range(round(seconds / loop.ts)):
        t, X = loop.step(t, X, torch.zeros(1, dtype=F64))
        xs.append(X[0, 0].clone())
    return torch.stack(xs)


def test_constant_disturbance_shifts_the_equilibrium_by_d_over_k():
    """m x'' + c x' + k x = d: x → d/k (decay rate c/2m = 1, so e^{−30} is left after 30 s)."""
    x = run(msd_loop(Uncertainty(d_constant=0.7)), 30.0)
    assert x[-1, 0].item() == pytest.approx(0.7 / 5.0, abs=1e-9)
    assert x[-1, 1].item() == pytest.approx(0.0, abs=1e-9)


def test_sinusoidal_disturbance_has_the_frequency_response_amplitude():
    """d = A sin ωt: steady-state amplitude A/√((k − mω²)² + (cω)²); d is held per substep
    (h = 0.01), a zero-order hold that changes the gain by O(ωh)."""
    A, w = 1.0, 2.0
    x = run(msd_loop(Uncertainty(d_amplitude=A, d_omega=w)), 40.0)
    amp = x[-round(2 * math.pi / w / 0.1) - 1 :, 0].abs().max().item()
    expected = A / math.hypot(5.0 - w**2, 2.0 * w)
    assert amp == pytest.approx(expected, rel=0.03)


def test_linear_delta_f_changes_the_stiffness():
    """Δf = l1·x1 with d: equilibrium x1 = d/(k − l1)."""
    unc = Uncertainty(d_constant=0.7, f_linear=(2.0, 0.0))
    x = run(msd_loop(unc), 40.0)
    assert x[-1, 0].item() == pytest.approx(0.7 / 3.0, abs=1e-7)


def test_state_dependent_delta_g_scales_the_input():
    """δg = 0.5 tanh x1, constant input u = 1: the equilibrium solves k x = 1 + 0.5 tanh x."""
    x = run(msd_loop(Uncertainty(g_tanh=(0.5, 0.0)), u=1.0), 40.0)
    lo, hi = 0.0, 1.0
    for _ in range(60):  # bisection on k x − 1 − 0.5 tanh x, increasing in x
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if 5 * mid - 1 - 0.5 * math.tanh(mid) < 0 else (lo, mid)
    assert x[-1, 0].item() == pytest.approx(lo, abs=1e-7)
    assert abs(lo - 0.2) > 1e-2  # δg made a difference


def test_time_varying_delta_f_acts_like_a_drive():
    """Δf = A sin ωt enters x2' directly, the same as d = A sin ωt for m = 1, G = 1."""
    xf = run(msd_loop(Uncertainty(f_amplitude=1.0, f_omega=2.0)), 10.0)
    xd = run(msd_loop(Uncertainty(d_amplitude=1.0, d_omega=2.0)), 10.0)
    # Δf is evaluated at every RK4 stage, d held per substep: the same up to O(h) per unit time
    assert (xf - xd).abs().max().item() < 5e-3
    assert xf.abs().max().item() > 0.1


def test_saturation_bounds_the_applied_input():
    """A double integrator under u = 1000 with |u| <= 2: x2(T) = 2T and x1(T) = T²."""
    loop = msd_loop(Uncertainty(saturation=2.0), u=1000.0, c=0.0, k=0.0)
    x = run(loop, 1.0)
    assert x[-1, 1].item() == pytest.approx(2.0, rel=1e-12)
    assert x[-1, 0].item() == pytest.approx(1.0, rel=1e-12)


def env_of(*overrides: str):
    cfg = compose_config("train", ["+exp=paper", *overrides])
    loop = make_loop(cfg, make_physics(cfg))
    return make_env(cfg.env, loop), loop


def test_measurement_noise_has_the_configured_std_and_is_seeded():
    env, _ = env_of("uncertainty=noise", "uncertainty.noise_std=0.1", "env.batch_size=4000")
    env.set_seed(3)
    obs = env.reset()["observation"]  # x = x̂ at reset: e is the noise alone
    assert obs.std().item() == pytest.approx(0.1, rel=0.03)
    assert abs(obs.mean().item()) < 4 * 0.1 / math.sqrt(obs.numel())
    env.set_seed(3)
    assert torch.equal(env.reset()["observation"], obs)
    env.set_seed(4)
    assert not torch.equal(env.reset()["observation"], obs)


def test_reward_uses_the_true_error_not_the_measured_one():
    env, _ = env_of("uncertainty=noise", "uncertainty.noise_std=0.5", "env.batch_size=8")
    env.set_seed(0)
    td = env.reset()
    td["action"] = torch.zeros(8, 1)
    nxt = env.step(td)["next"]
    e = nxt["state"][:, 0] - nxt["state"][:, 1]
    assert torch.allclose(nxt["reward"][:, 0], -(e**2).sum(-1).float(), atol=1e-6)


def test_randomisation_stays_in_range_differs_per_episode_and_is_seeded():
    env, _ = env_of("uncertainty=randomise", "env.batch_size=256")
    env.set_seed(5)
    draws = [env.reset()["plant_params"] for _ in range(3)]
    lo = torch.tensor([0.64, 4.4], dtype=F64)
    hi = torch.tensor([0.96, 6.6], dtype=F64)
    for P in draws:
        assert ((P >= lo) & (P <= hi)).all()
        assert (P.std(0) > 0.2 * (hi - lo) / math.sqrt(12)).all()  # spread over the range
    assert not torch.equal(draws[0], draws[1]) and not torch.equal(draws[1], draws[2])
    env.set_seed(5)
    assert torch.equal(env.reset()["plant_params"], draws[0])


def test_randomised_copies_follow_their_own_truth():
    """One env step of copy i equals the coupled plants built with that copy's m and k."""
    env, loop = env_of("uncertainty=randomise", "env.batch_size=4", "env.x0=[1.0,0.5]")
    env.set_seed(0)
    td = env.reset()
    td["action"] = torch.full((4, 1), 0.3)
    nxt = env.step(td)["next"]
    for i in range(4):
        m, k = td["plant_params"][i].tolist()
        true = dataclasses.replace(loop.true, m=m, k=k)
        ref = CoupledPlants(true, loop.model, loop.smc, ts=0.1, substeps=10)
        X0 = td["state"][i : i + 1]
        _, X1 = ref.step(torch.zeros(1, dtype=F64), X0, torch.full((1,), 0.3, dtype=F64))
        assert torch.allclose(nxt["state"][i], X1[0], atol=1e-12)
    assert not torch.allclose(nxt["state"][0, 0], nxt["state"][1, 0])


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("uncertainty.delta_g.amplitude=1.0", "must be < 1"),
        ("uncertainty.delta_f.linear=[1.0]", "needs 2 values"),
        ("uncertainty.saturation=0.0", "must be > 0"),
        ("uncertainty.noise_std=-1.0", "must be >= 0"),
        ("+uncertainty.randomise.mass=[1,2]", "not a parameter"),
        ("+uncertainty.randomise.m=[-1,2]", "must be > 0"),
        ("+uncertainty.randomise.k=[3,2]", "low <= high"),
    ],
)
def test_bad_uncertainty_values_are_one_line_config_errors(override, message):
    cfg = compose_config("train", ["+exp=paper", override])
    physics = make_physics(cfg)
    with pytest.raises(ConfigError, match=message) as err:
        make_uncertainty(cfg.uncertainty, physics.true)
    assert "\n" not in str(err.value) and "uncertainty." in str(err.value)


def test_training_runs_under_every_uncertainty_model(make_cfg):
    """Every preset composes, validates and trains end to end (tiny budget); the randomised
    parameters travel with the carrier, so the final metrics are finite."""
    from rlsmc.training.trainer import train

    from .test_train import TINY

    for preset in ("randomise", "noise", "saturation", "disturbance", "time_varying"):
        metrics = train(make_cfg("+exp=smoke", f"uncertainty={preset}", *TINY))
        assert all(math.isfinite(v) for v in metrics["final"]["train_start"]["rms_e"]), preset
