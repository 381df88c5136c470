"""The nominal SMC on the simplified model: σ̂' = −μ̂ sign σ̂ (Remark 2), reaching, the sliding
band, the motion on the surface, the paper's printed n = 2 law, a 3rd-order plant, and the
surface check. Expected values come from the closed-loop algebra, not from the code's output."""

from __future__ import annotations

import functools
import math
from pathlib import Path

import pytest
import torch
from omegaconf import OmegaConf

from rlsmc.control import NominalSMC, as_coefficients, make_smc, validate_surface
from rlsmc.dynamics.integrate import rk4_step
from rlsmc.dynamics.plants import make_plants
from rlsmc.dynamics.reference import Constant, Sine, make_reference
from rlsmc.runtime.errors import ConfigError

CONF = Path(__file__).resolve().parents[1] / "conf"
TS = 0.1  # the sample time; substeps split it into h = TS / substeps

MSD_MODEL = make_plants(OmegaConf.load(CONF / "plant" / "mass_spring_damper.yaml"))[1]
CHAIN_MODEL = make_plants(OmegaConf.load(CONF / "plant" / "chain3.yaml"))[1]
PAPER_REF = make_reference(OmegaConf.load(CONF / "reference" / "sine.yaml"))  # sin t − 1


def msd_smc(mu: float = 1.0) -> NominalSMC:
    return NominalSMC(MSD_MODEL, PAPER_REF, as_coefficients([1.0, 1.0]), mu)


def simulate(smc: NominalSMC, x0, h: float, t_end: float, law=None):
    """The model under a law held over each step of size h (the substep): t [N+1], x [N+1, B, n]."""
    law = law or smc.control
    x = torch.tensor(x0, dtype=torch.float64)
    xs = [x]
    steps = round(t_end / h)
    for j in range(steps):
        t = torch.tensor(j * h, dtype=torch.float64)
        u = law(t, x)
        x = rk4_step(lambda tau, z, u=u: smc.model.dynamics(tau, z, u), t, x, h)
        xs.append(x)
    t = torch.arange(steps + 1, dtype=torch.float64) * h
    return t, torch.stack(xs)


@functools.cache
def msd_run(substeps: int, mu: float = 1.0):
    """From x̂0 = [2, −1] (σ̂(0) = 1) and [0, 0] (σ̂(0) = 0) over the paper's 7 s."""
    smc = msd_smc(mu)
    t, x = simulate(smc, [[2.0, -1.0], [0.0, 0.0]], TS / substeps, 7.0)
    return t, x, smc.sigma(t[:, None], x)


def reaching_index(s: torch.Tensor) -> int:
    """First sample where σ̂ has changed sign (σ̂(0) ≠ 0)."""
    crossed = torch.sign(s) != torch.sign(s[0])
    return int(crossed.nonzero()[0])


def sigma_dot(smc: NominalSMC, t, x, u) -> torch.Tensor:
    """σ̂' on the model at (t, x) under input u: Σ_{i<n} a_i ê_{i+1} + a_n (x_n' − y^(n))."""
    e_hat, y_n = smc.tracking_error(t, x)
    xn_dot = smc.model.f(t, x) + smc.model.g(t, x) * u
    a = smc.a
    return (a[:-1] * e_hat[..., 1:]).sum(-1) + a[-1] * (xn_dot - y_n)


def printed_law(t, x):
    """Section V's printed n = 2 law: m̂[x̂2 + cos t − sin t + k̂/m̂ x̂1 + ĉ/m̂ x̂2] − m̂ sign σ̂."""
    m, c, k = MSD_MODEL.m, MSD_MODEL.c_lin, MSD_MODEL.k
    s = msd_smc().sigma(t, x)
    x1, x2 = x[..., 0], x[..., 1]
    return m * (x2 + torch.cos(t) - torch.sin(t) + k / m * x1 + c / m * x2) - m * torch.sign(s)


def random_states(n: int, count: int = 64, seed: int = 0):
    g = torch.Generator().manual_seed(seed)
    t = 10 * torch.rand(count, generator=g, dtype=torch.float64)
    x = 4 * torch.rand(count, n, generator=g, dtype=torch.float64) - 2
    return t, x


# -- the identity behind everything: σ̂' = −μ̂ sign σ̂ ------------------------------------------


def test_model_is_the_papers_simplified_plant():
    assert (MSD_MODEL.m, MSD_MODEL.c_lin, MSD_MODEL.k) == (1.0, 2.0, 5.0)
    assert (MSD_MODEL.c_quad, MSD_MODEL.b) == (0.0, 0.0)


@pytest.mark.parametrize("mu", [1.0, 2.5])
def test_sigma_dot_is_minus_mu_sign_sigma_pointwise(mu):
    smc = msd_smc(mu)
    t, x = random_states(2)
    s = smc.sigma(t, x)
    assert torch.allclose(sigma_dot(smc, t, x, smc.control(t, x)), -mu * torch.sign(s), atol=1e-12)


def test_general_law_is_the_printed_one_with_minus_x2():
    """û = m̂[−x̂2 + cos t − sin t + k̂/m̂ x̂1 + ĉ/m̂ x̂2] − m̂ sign σ̂ (eq. 6-7, Remark 2, a = [1, 1])."""
    smc = msd_smc()
    t, x = random_states(2)
    m, c, k = MSD_MODEL.m, MSD_MODEL.c_lin, MSD_MODEL.k
    x1, x2 = x[..., 0], x[..., 1]
    derived = m * (-x2 + torch.cos(t) - torch.sin(t) + k / m * x1 + c / m * x2)
    derived = derived - m * torch.sign(smc.sigma(t, x))
    assert torch.allclose(smc.control(t, x), derived, atol=1e-12)


def test_printed_law_gives_sigma_dot_2x2_minus_sign():
    """With +x̂2 the algebra gives σ̂' = 2 x̂2 − sign σ̂: no sliding unless x̂2 = 0."""
    smc = msd_smc()
    t, x = random_states(2)
    expected = 2 * x[..., 1] - torch.sign(smc.sigma(t, x))
    assert torch.allclose(sigma_dot(smc, t, x, printed_law(t, x)), expected, atol=1e-12)


# -- (a) reaching --------------------------------------------------------------------------------


@pytest.mark.parametrize("mu", [1.0, 2.0])
def test_reaching_time_and_rate(mu):
    """σ̂(0) = 1 from x̂0 = [2, −1] (ê = [3, −2]); σ̂ falls at rate μ̂ and reaches 0 at ≈ 1/μ̂.

    The law is held over each substep, so the slope is −μ̂ + O(h): the reaching time exceeds
    |σ̂(0)|/μ̂ by O(h), and halving h halves both the slope error and the overshoot."""
    stats = {}
    for substeps in (10, 20):
        h = TS / substeps
        t, _, s = msd_run(substeps, mu)
        s = s[:, 0]
        assert s[0].item() == pytest.approx(1.0, abs=1e-15)
        i = reaching_index(s)
        t_bound = abs(s[0].item()) / mu
        assert t_bound - h <= t[i].item() <= t_bound + 4 * h
        slopes = (s[1:i] - s[: i - 1]) / h  # strictly before the crossing
        assert (slopes < 0).all()
        stats[substeps] = ((slopes + mu).abs().max().item(), t[i].item() - t_bound)
    slope_err, late = stats[10]
    assert slope_err <= 0.05 * mu
    assert stats[20][0] <= 0.6 * slope_err  # slope → −μ̂ at first order in h
    assert stats[20][1] <= 0.7 * late + 1e-12


# -- (b) the sliding band ------------------------------------------------------------------------


def test_band_after_reaching_shrinks_with_the_substep():
    bands = {}
    for substeps in (10, 20):
        h = TS / substeps
        t, _, s = msd_run(substeps)
        i = reaching_index(s[:, 0])
        after = t >= t[i] + TS
        bands[substeps] = s[after, 0].abs().max().item()
        assert bands[substeps] <= 3 * 1.0 * h  # a few μ̂·h
        assert s[:, 1].abs().max().item() <= 3 * 1.0 * h  # started on the surface: never left
    assert bands[20] <= 0.6 * bands[10]


# -- (c) the motion on the surface ---------------------------------------------------------------


@pytest.mark.parametrize("substeps", [10, 20])
def test_on_the_surface_e1_decays_like_exp_minus_t(substeps):
    """a = [1, 1]: ê1' + ê1 = σ̂, so |ê1(t) − e^{−t} ê1(0)| ≤ sup|σ̂|·(1 − e^{−t}).

    From x̂0 = [0, 0]: ê(0) = [1, −1], σ̂(0) = 0, and x̂1(7) − y(7) = ê1(7) ≈ e^{−7}."""
    t, x, s = msd_run(substeps)
    e1 = x[:, 1, 0] - PAPER_REF(t)
    assert e1[0].item() == pytest.approx(1.0) and s[0, 1].item() == pytest.approx(0.0, abs=1e-15)
    band = s[:, 1].abs().max().item()
    deviation = (e1 - torch.exp(-t)).abs()
    assert (deviation <= 1.5 * band * (1 - torch.exp(-t)) + 1e-12).all()
    assert abs(e1[-1].item()) <= math.exp(-7.0) + band


# -- (d) the printed special case does not slide -------------------------------------------------


def test_printed_special_case_leaves_the_band():
    h = TS / 10
    smc = msd_smc()
    t, x = simulate(smc, [[0.0, 0.0]], h, 7.0, law=printed_law)
    s = smc.sigma(t[:, None], x)[:, 0]
    band = 3 * 1.0 * h
    assert s.abs().max().item() > 30 * band  # it drifts away (σ̂' = 2 x̂2 − sign σ̂)
    _, _, s_general = msd_run(10)
    assert s_general[:, 1].abs().max().item() <= band  # the derived law slides from there


# -- (e) a third-order plant ---------------------------------------------------------------------


def chain_smc(reference) -> NominalSMC:
    return NominalSMC(CHAIN_MODEL, reference, as_coefficients([1.0, 2.0, 1.0]), 1.0)


def test_chain3_sigma_dot_identity():
    smc = chain_smc(Sine(amplitude=0.7, omega=1.5, offset=0.2))
    t, x = random_states(3)
    s = smc.sigma(t, x)
    assert torch.allclose(sigma_dot(smc, t, x, smc.control(t, x)), -torch.sign(s), atol=1e-12)


@pytest.mark.parametrize("reference", [PAPER_REF, Constant(1.0)], ids=["sine", "constant"])
def test_chain3_reaches_slides_and_tracks(reference):
    """Surface s² + 2s + 1 = (s + 1)²: on σ̂ = 0, ê1 = (A + B τ) e^{−τ} after reaching (τ = t − t_r,
    A = ê1(t_r), B = ê2(t_r) + ê1(t_r)); a band |σ̂| ≤ δ adds at most δ·∫τe^{−τ}dτ = δ."""
    h = TS / 10
    smc = chain_smc(reference)
    t, x = simulate(smc, [[0.0, 0.0, 0.0]], h, 10.0)
    s = smc.sigma(t[:, None], x)[:, 0]
    e = x[:, 0, :] - reference.derivatives(t, 3)[..., :3]
    assert s[0].item() == pytest.approx(-1.0)  # sine: ê = [1, −1, 0]; constant 1: ê = [−1, 0, 0]
    i = reaching_index(s)
    assert 1.0 - h <= t[i].item() <= 1.0 + 4 * h
    band = s[t >= t[i] + TS].abs().max().item()
    assert band <= 3 * h
    tau = t[i:] - t[i]
    A, B = e[i, 0], e[i, 1] + e[i, 0]
    predicted = (A + B * tau) * torch.exp(-tau)
    sup = s[i:].abs().max().item()
    assert ((e[i:, 0] - predicted).abs() <= 1.5 * sup).all()
    assert e[t >= 8.0, 0].abs().max().item() <= 0.02 * e[0, 0].abs().item() + 1.5 * sup


# -- (f) the surface check -----------------------------------------------------------------------


@pytest.mark.parametrize(
    "a",
    [[1.0, 1.0], [3.0, 0.5], [1.0, 2.0, 1.0], [0.1, 5.0, 2.0], [1.0, 3.0, 3.0, 1.0], [6, 11, 6, 1]],
)
def test_hurwitz_surfaces_are_accepted(a):
    validate_surface(a, len(a))


@pytest.mark.parametrize(
    ("a", "order", "message"),
    [
        ([1.0, 0.0], 2, "> 0"),
        ([1.0, -1.0], 2, "> 0"),
        ([-1.0, 2.0, 1.0], 3, "> 0"),
        ([1.0, float("nan")], 2, "> 0"),
        ([1.0, 1.0, 1.0], 2, "needs 2"),
        ([1.0], 2, "needs 2"),
        # s³ + s² + s + 10: all positive, but a3·a2 = 1 < a4·a1 = 10 (Routh), so not Hurwitz
        ([10.0, 1.0, 1.0, 1.0], 4, "not Hurwitz"),
    ],
)
def test_bad_surfaces_are_rejected(a, order, message):
    with pytest.raises(ValueError, match=message):
        validate_surface(a, order)


def test_make_smc_reports_config_errors():
    cfg = OmegaConf.create({"surface": [1.0, -1.0], "mu": 1.0})
    with pytest.raises(ConfigError, match=r"smc\.surface"):
        make_smc(cfg, MSD_MODEL, PAPER_REF)
    cfg = OmegaConf.create({"surface": [1.0, 1.0], "mu": 0.0})
    with pytest.raises(ConfigError, match=r"smc\.mu"):
        make_smc(cfg, MSD_MODEL, PAPER_REF)
