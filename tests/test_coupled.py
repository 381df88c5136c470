"""The coupled plants (original under û(t, x) + u1, simplified closed loop) and the oracle."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import torch
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from rlsmc.dynamics.plants import make_plants
from rlsmc.runtime.errors import ConfigError
from rlsmc.sim.coupled import CoupledPlants
from rlsmc.sim.physics import make_loop, make_physics

CONF = Path(__file__).resolve().parents[1] / "conf"
F64 = torch.float64


def build(*overrides: str, law: str = "nominal") -> CoupledPlants:
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = compose("train", overrides=["+exp=paper", *overrides])
    return make_loop(cfg, make_physics(cfg), law=law)


def per_substep(loop: CoupledPlants) -> CoupledPlants:
    """The same loop sampled at every substep (ts = h, one substep): the contract holds the
    model-based laws per substep, so this visits exactly the states of the original loop."""
    return CoupledPlants(
        loop.true,
        loop.model,
        loop.smc,
        ts=loop.h,
        substeps=1,
        integrator=loop.integrator,
        law=loop.law,
        oracle=loop.oracle,
    )


def run(loop: CoupledPlants, x0, xhat0, samples: int, u1=None):
    """States at every sample: t [K+1], X [K+1, B, 2, n]; u1 [K, B] held per sample (or 0)."""
    X = torch.stack([torch.tensor(x0, dtype=F64), torch.tensor(xhat0, dtype=F64)], dim=-2)
    t = torch.zeros(X.shape[0], dtype=F64)
    ts, Xs = [t], [X]
    for k in range(samples):
        u = torch.zeros(X.shape[0], dtype=F64) if u1 is None else u1[k]
        t, X = loop.step(t, X, u)
        ts.append(t)
        Xs.append(X)
    return torch.stack(ts)[:, 0], torch.stack(Xs)


# -- (a) no mismatch, no correction: the two plants coincide -------------------------------------


def test_zero_mismatch_keeps_e_exactly_zero():
    loop = build("plant.mismatch=0")
    assert loop.true.params() == loop.model.params()
    starts = [[0.0, 0.0], [2.0, -1.0]]
    _, X = run(loop, starts, starts, 70)
    assert loop.error(X).abs().max().item() == 0.0


# -- (b) the oracle drives the error system to the surface and along it -------------------------


@pytest.fixture(scope="module")
def oracle_runs():
    out = {}
    for substeps in (10, 20):
        loop = per_substep(build(f"env.substeps={substeps}", law="oracle"))
        t, X = run(loop, [[2.0, -1.0]], [[0.0, 0.0]], 70 * substeps)
        out[substeps] = (loop, t, X[:, 0])
    return out


def test_oracle_reaches_within_sigma0_over_eta(oracle_runs):
    """σ(0) = e1 + e2 = 2 − 1 = 1, σ' = −η sign σ (η = 1): reaching at |σ(0)|/η = 1 s, late by
    O(h) because the law is held over a substep (halving h at least ~halves the lateness)."""
    late = {}
    for substeps, (loop, t, X) in oracle_runs.items():
        s = loop.sigma(X)
        assert s[0].item() == pytest.approx(1.0)
        i = int((s <= 0).nonzero()[0])
        late[substeps] = t[i].item() - 1.0 / loop.oracle.eta
        assert -loop.h <= late[substeps] <= 12 * loop.h
    assert late[20] <= 0.6 * late[10]


def test_oracle_error_decays_on_the_surface(oracle_runs):
    """After reaching, e1' + e1 = σ with |σ| ≤ δ: |e1(t) − e1(t_r) e^{−(t − t_r)}| ≤ δ."""
    for loop, t, X in oracle_runs.values():
        s, e = loop.sigma(X), loop.error(X)
        i = int((s <= 0).nonzero()[0])
        band = s[i:].abs().max().item()
        assert band <= 3 * loop.oracle.eta * loop.h
        decay = e[i, 0] * torch.exp(-(t[i:] - t[i]))
        assert ((e[i:, 0] - decay).abs() <= 1.5 * band).all()
        bound = abs(e[i, 0].item()) * math.exp(-(7.0 - t[i].item())) + 1.5 * band
        assert abs(e[-1, 0].item()) <= bound
        # while reaching, e1' = σ − e1 with 0 ≤ σ ≤ 1 and e1(0) = 2 keeps e1 ≤ 2; t_r ≤ 1 + 12h
        assert abs(e[-1, 0].item()) <= 2 * math.exp(-(7.0 - 1.0 - 12 * loop.h)) + 1.5 * band


def test_oracle_from_equal_starts_stays_in_a_band():
    """x0 = x̂0: σ(0) = 0, so e stays within a band that shrinks with h."""
    peaks = {}
    for substeps in (10, 20):
        loop = build(f"env.substeps={substeps}", law="oracle")
        _, X = run(loop, [[0.0, 0.0], [2.0, -1.0]], [[0.0, 0.0], [2.0, -1.0]], 70)
        peaks[substeps] = loop.error(X).abs().max().item()
        assert peaks[substeps] <= 3 * loop.h * 2.5  # |e1| ≤ 1.5δ, |e2| = |σ − e1| ≤ 2.5δ
    assert peaks[20] <= 0.6 * peaks[10]


# -- (c) without a correction the mismatch shows -------------------------------------------------


def test_nominal_alone_does_not_track_the_true_plant():
    nominal = build()
    oracle = build(law="oracle")
    _, Xn = run(nominal, [[0.0, 0.0]], [[0.0, 0.0]], 70)
    _, Xo = run(oracle, [[0.0, 0.0]], [[0.0, 0.0]], 70)
    e_nominal = nominal.error(Xn).abs().max().item()
    e_oracle = oracle.error(Xo).abs().max().item()
    assert e_nominal > 0.5
    assert e_nominal > 20 * e_oracle


# -- (d) batching --------------------------------------------------------------------------------


@pytest.mark.parametrize("law", ["nominal", "oracle"])
def test_batched_equals_unbatched(law):
    loop = build(law=law)
    g = torch.Generator().manual_seed(1)
    x0 = (4 * torch.rand(5, 2, generator=g, dtype=F64) - 2).tolist()
    xhat0 = (4 * torch.rand(5, 2, generator=g, dtype=F64) - 2).tolist()
    u1 = torch.randn(20, 5, generator=g, dtype=F64)
    _, batched = run(loop, x0, xhat0, 20, u1)
    for b in range(5):
        _, single = run(loop, [x0[b]], [xhat0[b]], 20, u1[:, b : b + 1])
        assert (batched[:, b] - single[:, 0]).abs().max().item() <= 1e-12


# -- the sampling contract -----------------------------------------------------------------------


def test_one_sample_is_substeps_held_law_steps_with_u1_held():
    loop = build()
    fine = per_substep(loop)
    g = torch.Generator().manual_seed(2)
    u1 = torch.randn(7, 3, generator=g, dtype=F64)
    x0 = [[0.5, -0.2], [2.0, -1.0], [-1.0, 1.0]]
    t, coarse = run(loop, x0, [[0.0, 0.0]] * 3, 7, u1)
    u1_fine = u1.repeat_interleave(loop.substeps, dim=0)
    t_f, fine_X = run(fine, x0, [[0.0, 0.0]] * 3, 7 * loop.substeps, u1_fine)
    assert torch.allclose(t, t_f[:: loop.substeps], atol=1e-12, rtol=0)
    assert (coarse - fine_X[:: loop.substeps]).abs().max().item() <= 1e-10


@pytest.mark.parametrize("reference", [[], ["reference=smooth_step"], ["reference.omega=2.0"]])
def test_preview_is_the_next_samples_simplified_row(reference):
    """x_hat_next (CoupledPlants.preview): the simplified loop advanced one sample alone equals
    row SIMPLIFIED of the coupled sample, whatever u1, the original plant's state or the time."""
    loop = build(*reference, "plant.mismatch=1")
    g = torch.Generator().manual_seed(3)
    X = 4 * torch.rand(6, 2, 2, generator=g, dtype=F64) - 2
    t = 7 * torch.rand(6, generator=g, dtype=F64)
    u1 = 10 * torch.randn(6, generator=g, dtype=F64)
    _, X_next = loop.step(t, X, u1)
    preview = loop.preview(t, X)
    assert preview.shape == (6, 2)
    assert (preview - X_next[:, 1]).abs().max().item() <= 1e-12
    # and it is a preview, not the current state: the loop moved
    assert (preview - X[:, 1]).abs().min().item() > 1e-4


def test_float32_runs_in_float32():
    loop32, loop64 = build("env.dtype=float32"), build()
    X = torch.tensor([[[2.0, -1.0], [0.0, 0.0]]])
    t32, X32 = loop32.step(torch.zeros(1), X.float(), torch.zeros(1))
    _, X64 = loop64.step(torch.zeros(1, dtype=F64), X.double(), torch.zeros(1, dtype=F64))
    assert X32.dtype == torch.float32 and t32.dtype == torch.float32
    assert loop32.controls(t32, X32, torch.zeros(1)).u.dtype == torch.float32
    assert torch.allclose(X32.double(), X64, atol=1e-4, rtol=0)


# -- (e) the mismatch scale ----------------------------------------------------------------------


def plants_at(name: str, scale: float):
    node = OmegaConf.load(CONF / "plant" / f"{name}.yaml")
    node.mismatch = scale
    return make_plants(node)


def test_mismatch_scale_moves_the_truth_from_the_model():
    node = OmegaConf.load(CONF / "plant" / "mass_spring_damper.yaml")
    model, truth = dict(node.model), dict(node.truth)
    assert plants_at("mass_spring_damper", 0.0)[0].params() == model
    assert plants_at("mass_spring_damper", 1.0)[0].params() == truth
    mid = plants_at("mass_spring_damper", 0.5)[0].params()
    assert mid == pytest.approx({"m": 0.9, "c_lin": 1.0, "c_quad": 1.1, "k": 5.25, "b": 0.75})
    for scale in (0.0, 0.5, 1.0):
        assert plants_at("mass_spring_damper", scale)[1].params() == model


def test_mismatch_scale_on_list_parameters():
    mid = plants_at("chain3", 0.5)[0]
    assert list(mid.c) == pytest.approx([1.0, 3.0, 3.25])
    assert list(mid.d) == pytest.approx([0.2, 0.0, 0.0])
    assert mid.gain == pytest.approx(0.9)


def test_negative_mismatch_is_a_config_error():
    with pytest.raises(ConfigError, match=r"plant\.mismatch"):
        plants_at("mass_spring_damper", -0.5)
