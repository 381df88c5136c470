"""The model-based baselines on the original plant (rlsmc/control/laws.py) against the closed-loop
algebra of docs/baselines.md: σ̂' = p − Γ·(gain term) on the tracking surface σ̂ of x, with
p = (1 − Γ)·drift + a_n (F − f) the mismatch and Γ = G/ĝ (1 without mismatch, 1.25 in the paper).
Runs are sampled at every substep (ts = h) so every held law value is visible."""

from __future__ import annotations

import functools
import math

import pytest
import torch

from rlsmc.evaluation.run import evaluate
from rlsmc.runtime.errors import ConfigError
from rlsmc.sim.coupled import CoupledPlants
from rlsmc.sim.physics import make_loop, make_physics

from .conftest import compose_config

F64 = torch.float64


def build(law: str, *overrides: str) -> tuple[CoupledPlants, object]:
    """The paper's loop under `law`, sampled at every substep (ts = h, one substep)."""
    cfg = compose_config("evaluate", ["+exp=paper", *overrides])
    physics = make_physics(cfg)
    loop = make_loop(cfg, physics, law=law)
    fine = CoupledPlants(
        loop.true,
        loop.model,
        loop.smc,
        ts=loop.h,
        substeps=1,
        integrator=loop.integrator,
        law=loop.control_law,
    )
    return fine, physics


def run(loop: CoupledPlants, x0, t_end: float, u1=None):
    """t [K+1], x [K+1, n] (the original plant), z [K+1, ...] from x0 = x̂0, one copy."""
    X = torch.tensor([[x0, x0]], dtype=F64)
    t = torch.zeros(1, dtype=F64)
    z = loop.initial_law_state(1)
    ts, xs, zs = [t], [X[:, 0]], [z]
    for k in range(round(t_end / loop.ts)):
        u = torch.zeros(1, dtype=F64) if u1 is None else u1[k]
        t, X, z = loop.advance(t, X, u, z)
        ts.append(t)
        xs.append(X[:, 0])
        zs.append(z)
    zs = None if z is None else torch.cat(zs)
    return torch.cat(ts), torch.cat(xs), zs


def mismatch(physics, t, x):
    """(p, Γ) along a trajectory: σ̂' = p − Γ·(the law's term)/1 with u = −(drift + term)/(a_n ĝ)."""
    drift, _, _ = physics.smc.parts(t, x)
    gamma = physics.true.g(t, x) / physics.model.g(t, x)
    a_n = physics.smc.a[-1]
    return (1 - gamma) * drift + a_n * (physics.true.f(t, x) - physics.model.f(t, x)), gamma


@functools.cache
def boundary_layer_zero_mismatch(substeps: int):
    loop, physics = build(
        "boundary_layer",
        "plant.mismatch=0",
        "smc.boundary_layer.gain=2",
        "smc.boundary_layer.phi=0.1",
        f"env.substeps={substeps}",
    )
    t, x, _ = run(loop, [2.0, -1.0], 2.0)
    return t, physics.smc.sigma(t, x)


def test_boundary_layer_without_mismatch_follows_the_saturated_reaching_law():
    """Γ = 1, p = 0: σ̂' = −k sat(σ̂/φ). From σ̂(0) = (2 + 1) + (−1 − 1) = 1 with k = 2, φ = 0.1:
    σ̂ = 1 − 2t down to the layer edge φ at t = 0.45, then φ e^{−(k/φ)(t − 0.45)}. The law is
    held over each substep, so the error is O(h): halving h halves it."""
    err = {}
    for substeps in (10, 20):
        t, s = boundary_layer_zero_mismatch(substeps)
        expected = torch.where(t <= 0.45, 1 - 2 * t, 0.1 * torch.exp(-20 * (t - 0.45)))
        err[substeps] = (s - expected).abs().max().item()
        assert s[0].item() == pytest.approx(1.0)
    assert err[10] <= 0.03
    assert err[20] <= 0.6 * err[10]


def test_boundary_layer_keeps_sigma_inside_phi_max_p_over_gamma_k():
    """Inside the layer σ̂' = p − (Γk/φ) σ̂, so from σ̂(0) = 0 (start [0, 0]) |σ̂| stays below
    φ·max|p|/(Γk) (the paper's gains: 0.2·16.4/18.75 ≈ 0.154), up to O(h)."""
    loop, physics = build("boundary_layer")
    t, x, _ = run(loop, [0.0, 0.0], 7.0)
    s = physics.smc.sigma(t, x)
    p, gamma = mismatch(physics, t, x)
    law = loop.control_law
    bound = law.phi * p.abs().max().item() / (gamma.min().item() * law.gain)
    assert s[0].item() == 0.0
    assert s.abs().max().item() <= bound + 2 * loop.ts
    assert s.abs().max().item() >= 0.5 * bound  # the mismatch does push σ̂ to the layer's side


@functools.cache
def super_twisting_run(substeps: int, *overrides: str, x0=(0.0, 0.0)):
    loop, physics = build("super_twisting", f"env.substeps={substeps}", *overrides)
    t, x, z = run(loop, list(x0), 7.0)
    return loop, physics, t, x, z


def test_super_twisting_without_mismatch_converges_to_an_h_squared_band():
    """Γ = 1, p = 0: the pure super-twisting σ̂' = −k1|σ̂|^½ sign σ̂ − v, v' = k2 sign σ̂ reaches
    σ̂ = 0 in finite time; sampled every h, the sliding accuracy is |σ̂| = O(h²) and the
    integrator switches by k2·h per substep around 0."""
    band, v_band = {}, {}
    for substeps in (10, 20):
        loop, physics, t, x, z = super_twisting_run(substeps, "plant.mismatch=0", x0=(2.0, -1.0))
        s = physics.smc.sigma(t, x)
        late = t >= 3.0
        band[substeps] = s[late].abs().max().item()
        v_band[substeps] = z[late].abs().max().item()
        assert v_band[substeps] <= loop.control_law.k2 * loop.ts * (1 + 1e-9)
    assert band[10] <= 0.01
    assert band[20] <= 0.35 * band[10]  # O(h²): a quarter, with margin


def test_super_twisting_integrator_estimates_the_mismatch():
    """On the surface σ̂' ≈ 0, so Γ v → p − Γ k1|σ̂|^½ sign σ̂ = p + O(h): the integrator state,
    carried across substeps and samples, learns the unknown mismatch (|p| up to ≈ 16 here)."""
    err = {}
    for substeps in (10, 20):
        _, physics, t, x, z = super_twisting_run(substeps)
        p, gamma = mismatch(physics, t, x)
        after = t >= 1.0
        err[substeps] = (gamma * z[:, 0] - p)[after].abs().max().item()
        assert p[after].abs().max().item() > 10  # a real mismatch to estimate
        assert physics.smc.sigma(t, x)[after].abs().max().item() <= 0.02
    assert err[10] <= 1.0
    assert err[20] <= 0.6 * err[10]


@pytest.mark.parametrize("law", ["boundary_layer", "super_twisting"])
def test_one_sample_is_substeps_held_law_steps(law):
    """The sampling contract with the law's state: a loop sampled at ts with 10 substeps visits
    exactly the states of the same loop sampled every substep, v carried throughout."""
    cfg = compose_config("evaluate", ["+exp=paper"])
    coarse = make_loop(cfg, make_physics(cfg), law=law)
    fine, _ = build(law)
    x0 = [[0.5, -0.2], [2.0, -1.0]]
    X = torch.tensor([[x, x] for x in x0], dtype=F64)
    Xf, t, tf = X.clone(), torch.zeros(2, dtype=F64), torch.zeros(2, dtype=F64)
    z, zf = coarse.initial_law_state(2), fine.initial_law_state(2)
    zero = torch.zeros(2, dtype=F64)
    for _ in range(7):
        t, X, z = coarse.advance(t, X, zero, z)
        for _ in range(coarse.substeps):
            tf, Xf, zf = fine.advance(tf, Xf, zero, zf)
        assert torch.allclose(t, tf, atol=1e-12, rtol=0)
        assert (X - Xf).abs().max().item() <= 1e-10
        if z is not None:
            assert (z - zf).abs().max().item() <= 1e-10


def test_stateful_law_refuses_step_without_its_state():
    loop, _ = build("super_twisting")
    X = torch.zeros(1, 2, 2, dtype=F64)
    with pytest.raises(ValueError, match="advance"):
        loop.step(torch.zeros(1, dtype=F64), X, torch.zeros(1, dtype=F64))


def test_model_based_laws_ignore_u1_and_report_their_own():
    """u1 of a model-based law is u − û(t, x), whatever the policy says."""
    for law in ("boundary_layer", "super_twisting", "oracle"):
        loop, _ = build(law)
        X = torch.tensor([[[0.3, -0.1], [0.0, 0.0]]], dtype=F64)
        z = loop.initial_law_state(1)
        t = torch.zeros(1, dtype=F64)
        a = loop.controls(t, X, torch.zeros(1, dtype=F64), z)
        b = loop.controls(t, X, torch.full((1,), 5.0, dtype=F64), z)
        assert torch.equal(a.u, b.u)
        torch.testing.assert_close(a.u1, a.u - a.u_hat, rtol=0, atol=1e-15)


def test_nominal_law_is_u_hat_plus_u1_exactly():
    loop, _ = build("nominal")
    X = torch.tensor([[[0.3, -0.1], [0.2, 0.4]]], dtype=F64)
    u1 = torch.tensor([0.7], dtype=F64)
    c = loop.controls(torch.zeros(1, dtype=F64), X, u1)
    assert torch.equal(c.u, c.u_hat + u1) and torch.equal(c.u1, u1) and c.z_rate is None


@pytest.mark.parametrize(
    ("override", "key"),
    [
        ("smc.boundary_layer.gain=-1", "smc.boundary_layer.gain"),
        ("smc.boundary_layer.phi=0", "smc.boundary_layer.phi"),
        ("smc.super_twisting.k2=0", "smc.super_twisting.k2"),
        ("eval.settle_delta=0", "eval.settle_delta"),
    ],
)
def test_bad_gain_is_a_config_error_naming_the_key(override, key, tmp_path):
    law = "super_twisting" if "super" in key else "boundary_layer"
    cfg = compose_config("evaluate", ["+exp=paper", f"controller={law}", override], tmp_path)
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        evaluate(cfg)
    assert not (tmp_path / "metrics.json").exists()


@pytest.mark.parametrize("law", ["boundary_layer", "super_twisting"])
def test_evaluate_runs_each_baseline(law, tmp_path):
    """scripts/evaluate.py's job for the baselines: trajectory, flat metrics, the named starts;
    both beat the nominal law on tracking (the mismatch is what they are designed for)."""
    cfg = compose_config("evaluate", ["+exp=paper", f"controller={law}"], tmp_path)
    m = evaluate(cfg)
    nominal = evaluate(compose_config("evaluate", ["+exp=paper"], tmp_path / "nominal"))
    assert (tmp_path / "trajectory.csv").is_file() and (tmp_path / "metrics.json").is_file()
    assert m["controller"] == law and m["law"] == law
    assert set(m["starts"]) == {"train_start", "generalisation"}
    assert m["starts"]["generalisation"]["x0"] == [2.0, -1.0]
    assert m["starts"]["train_start"]["rms_e"] == m["rms_e"]  # eval.x0 is the training start
    assert m["rms_track"] < 0.5 * nominal["rms_track"]
    assert math.isfinite(m["tv_u"]) and m["sign_flips_du"] >= 0
