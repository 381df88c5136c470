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
