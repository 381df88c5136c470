"""Reference signals: derivatives against closed forms and central finite differences."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import torch
from omegaconf import OmegaConf

from rlsmc.dynamics.reference import Constant, Sine, SmoothStep, SumOfSines, make_reference
from rlsmc.runtime.errors import ConfigError

CONF = Path(__file__).resolve().parents[1] / "conf"
T = torch.linspace(-1.0, 8.0, 37, dtype=torch.float64)
ORDER = 4


def central_difference(ref, t: torch.Tensor, k: int, h: float = 1e-4) -> torch.Tensor:
    """d/dt of the (k-1)-th derivative, by a central difference (error O(h²))."""
    return (ref.derivatives(t + h, k)[..., k - 1] - ref.derivatives(t - h, k)[..., k - 1]) / (2 * h)


def sine_closed_form(a, w, p, t, k):
    """d^k/dt^k a·sin(w t + p), written out case by case."""
    x = w * t + p
    return [
        a * torch.sin(x),
        a * w * torch.cos(x),
        -a * w**2 * torch.sin(x),
        -a * w**3 * torch.cos(x),
        a * w**4 * torch.sin(x),
    ][k]


def sech2(s):
    return 1.0 / torch.cosh(s) ** 2


REFERENCES = {
    "sine": Sine(amplitude=1.3, omega=2.0, phase=0.4, offset=-1.0),
    "paper_sine": Sine(),
    "sum_of_sines": SumOfSines(amplitudes=[1.0, 0.3], omegas=[1.0, 3.0], phases=[0.0, 0.5]),
    "constant": Constant(value=2.5),
    "smooth_step": SmoothStep(start=-1.0, end=2.0, t0=1.0, width=0.5),
}


@pytest.mark.parametrize("name", list(REFERENCES))
def test_shape_and_value(name):
    ref = REFERENCES[name]
    t = T.reshape(37, 1).expand(37, 3)
    out = ref.derivatives(t, ORDER)
    assert out.shape == (37, 3, ORDER + 1)
    assert out.dtype == torch.float64
    assert torch.equal(ref(T), ref.derivatives(T, ORDER)[..., 0])


@pytest.mark.parametrize("name", list(REFERENCES))
@pytest.mark.parametrize("k", range(1, ORDER + 1))
def test_derivative_matches_finite_difference(name, k):
    ref = REFERENCES[name]
    analytic = ref.derivatives(T, ORDER)[..., k]
    scale = 1.0 + ref.derivatives(T, ORDER)[..., k - 1].abs().max().item()
    assert torch.allclose(analytic, central_difference(ref, T, k), atol=1e-6 * scale, rtol=0)


def test_sine_closed_form():
    ref = REFERENCES["sine"]
    out = ref.derivatives(T, ORDER)
    for k in range(ORDER + 1):
        expected = sine_closed_form(1.3, 2.0, 0.4, T, k) + (-1.0 if k == 0 else 0.0)
        assert torch.allclose(out[..., k], expected, atol=1e-12, rtol=0)


def test_paper_reference_is_sin_t_minus_1():
    out = REFERENCES["paper_sine"].derivatives(T, 2)
    assert torch.allclose(out[..., 0], torch.sin(T) - 1, atol=1e-15, rtol=0)
    assert torch.allclose(out[..., 1], torch.cos(T), atol=1e-15, rtol=0)
    assert torch.allclose(out[..., 2], -torch.sin(T), atol=1e-15, rtol=0)


def test_sum_of_sines_closed_form():
    out = REFERENCES["sum_of_sines"].derivatives(T, ORDER)
    for k in range(ORDER + 1):
        expected = sine_closed_form(1.0, 1.0, 0.0, T, k) + sine_closed_form(0.3, 3.0, 0.5, T, k)
        assert torch.allclose(out[..., k], expected, atol=1e-12, rtol=0)


def test_constant_has_zero_derivatives():
    out = REFERENCES["constant"].derivatives(T, ORDER)
    assert torch.all(out[..., 0] == 2.5)
    assert torch.all(out[..., 1:] == 0)


def test_smooth_step_closed_form():
    """y = start + span/2·(1 + tanh s), s = (t − t0)/w; tanh' = sech², tanh'' = −2 tanh sech²,
    tanh''' = 4 tanh² sech² − 2 sech⁴."""
    out = REFERENCES["smooth_step"].derivatives(T, 3)
    s = (T - 1.0) / 0.5
    th, se = torch.tanh(s), sech2(s)
    half = 1.5
    assert torch.allclose(out[..., 0], -1.0 + half * (1 + th), atol=1e-12, rtol=0)
    assert torch.allclose(out[..., 1], half * se / 0.5, atol=1e-12, rtol=0)
    assert torch.allclose(out[..., 2], half * (-2 * th * se) / 0.5**2, atol=1e-12, rtol=0)
    third = 4 * th**2 * se - 2 * se**2
    assert torch.allclose(out[..., 3], half * third / 0.5**3, atol=1e-10, rtol=0)
    # the limits: start far before t0, end far after
    far = REFERENCES["smooth_step"].derivatives(torch.tensor([-50.0, 50.0], dtype=torch.float64), 2)
    assert far[0, 0].item() == pytest.approx(-1.0) and far[1, 0].item() == pytest.approx(2.0)
    assert far[:, 1:].abs().max().item() < 1e-12


@pytest.mark.parametrize("name", ["sine", "sum_of_sines", "constant", "smooth_step"])
def test_config_files_build(name):
    node = OmegaConf.load(CONF / "reference" / f"{name}.yaml")
    ref = make_reference(node)
    assert type(ref).__name__.lower().replace("_", "") == name.replace("_", "")
    assert math.isfinite(ref(torch.tensor(0.3, dtype=torch.float64)).item())


def test_unknown_reference_and_key_are_config_errors():
    with pytest.raises(ConfigError, match=r"reference\.name"):
        make_reference({"name": "square"})
    with pytest.raises(ConfigError, match=r"reference\.freq"):
        make_reference({"name": "sine", "freq": 1.0})


# -- per-copy fields (evaluation suites): tensors [B] along t's leading axis --------------------

B_A = torch.tensor([1.0, 1.5, 0.7], dtype=torch.float64)
B_W = torch.tensor([1.0, 2.0, 0.5], dtype=torch.float64)
B_P = torch.tensor([0.0, 0.3, -1.2], dtype=torch.float64)
B_OFF = torch.tensor([-1.0, 0.0, 2.0], dtype=torch.float64)


@pytest.mark.parametrize("shape", ["[B]", "[B, 1]"])
def test_per_copy_sine_has_the_analytic_derivatives(shape):
    t = torch.tensor([0.3, 2.0, 5.5], dtype=torch.float64)
    t = t if shape == "[B]" else t[:, None]
    out = Sine(amplitude=B_A, omega=B_W, phase=B_P, offset=B_OFF).derivatives(t, ORDER)
    assert out.shape == (*t.shape, ORDER + 1)
    for i in range(3):
        a, w, p, ti = B_A[i].item(), B_W[i].item(), B_P[i].item(), t.reshape(-1)[i]
        for k in range(ORDER + 1):
            want = sine_closed_form(a, w, p, ti, k) + (B_OFF[i].item() if k == 0 else 0.0)
            assert out.reshape(3, ORDER + 1)[i, k].item() == pytest.approx(want.item(), abs=1e-12)


def test_per_copy_references_equal_one_reference_per_copy():
    t = torch.linspace(0.0, 7.0, 3, dtype=torch.float64)[:, None]
    per_copy = {
        "sum_of_sines": (
            SumOfSines(B_A[:, None].repeat(1, 2), B_W[:, None].repeat(1, 2), None, B_OFF),
            [
                SumOfSines([a, a], [w, w], None, o)
                for a, w, o in zip(B_A.tolist(), B_W.tolist(), B_OFF.tolist(), strict=True)
            ],
        ),
        "constant": (Constant(B_OFF), [Constant(o) for o in B_OFF.tolist()]),
        "smooth_step": (
            SmoothStep(B_OFF, B_A, B_W, B_A / 2),
            [
                SmoothStep(float(s), float(e), float(t0), float(e) / 2)
                for s, e, t0 in zip(B_OFF.tolist(), B_A.tolist(), B_W.tolist(), strict=True)
            ],
        ),
    }
    for name, (ref, singles) in per_copy.items():
        out = ref.derivatives(t, ORDER)
        for i, single in enumerate(singles):
            want = single.derivatives(t[i], ORDER)
            assert torch.allclose(out[i], want, atol=1e-12, rtol=0), name


def test_batch_references_mixes_classes_per_copy():
    from rlsmc.dynamics.reference import Mixture, batch_references

    refs = [Sine(), SmoothStep(), Sine(amplitude=1.5), Constant(0.5), SumOfSines([1.0], [2.0])]
    mixed = batch_references(refs, torch.float64)
    assert isinstance(mixed, Mixture) and len(mixed.parts) == 4
    t = torch.tensor([0.4, 1.1, 2.0, 3.0, 6.5], dtype=torch.float64)[:, None]
    out = mixed.derivatives(t, ORDER)
    for i, ref in enumerate(refs):
        assert torch.allclose(out[i], ref.derivatives(t[i], ORDER), atol=1e-12, rtol=0)
    one_class = batch_references([Sine(), Sine(omega=2.0)], torch.float64)
    assert isinstance(one_class, Sine) and one_class.omega.tolist() == [1.0, 2.0]
