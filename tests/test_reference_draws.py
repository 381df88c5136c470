"""References drawn per episode and env copy (env.reference_draws): ranges, weights, seeding,
partial resets, and each copy against an env built with its reference as the only one."""

from __future__ import annotations

import json

import pytest
import torch
from torchrl.envs.utils import check_env_specs

from rlsmc.dynamics.reference import Sine, SmoothStep
from rlsmc.dynamics.reference_draws import make_reference_family
from rlsmc.runtime.errors import ConfigError
from rlsmc.sim.physics import make_loop, make_physics
from rlsmc.training.env import make_env
from rlsmc.training.trainer import train

from .conftest import compose_config

DRAWS = (
    "env.reference_draws={sine: {amplitude: [0.5, 1.5], omega: [0.5, 2.0], offset: [-1.5, 0.0]},"
    " smooth_step: {weight: 0.5, start: -1.0, end: [0.0, 1.0], t0: [0.5, 2.0]}}"
)
FIELDS = {  # columns of a draw: [class, sine's 4 fields, smooth_step's 4 fields]
    "sine": ("amplitude", "omega", "phase", "offset"),
    "smooth_step": ("start", "end", "t0", "width"),
}


def build(*overrides):
    cfg = compose_config("train", ["+exp=paper", "env.features=[e,ref]", *overrides])
    return make_env(cfg.env, make_loop(cfg, make_physics(cfg))), cfg


def reference_of(row: torch.Tensor):
    """The reference of one draw, built by hand from its columns."""
    values = row.tolist()
    if values[0] == 0:
        return Sine(**dict(zip(FIELDS["sine"], values[1:5], strict=True)))
    return SmoothStep(**dict(zip(FIELDS["smooth_step"], values[5:9], strict=True)))


def test_draws_are_in_range_weighted_seeded_and_renewed():
    env, _ = build("env.batch_size=600", DRAWS)
    check_env_specs(env)
    env.set_seed(3)
    first = env.reset()["reference_params"]
    second = env.reset()["reference_params"]
    env.set_seed(3)
    assert torch.equal(env.reset()["reference_params"], first)
    assert not torch.equal(first, second)
    kind = first[:, 0]
    assert set(kind.tolist()) == {0.0, 1.0}
    assert abs((kind == 1).float().mean().item() - 0.5 / 1.5) < 0.06  # weight 0.5 against 1
    lo = torch.tensor([0.5, 0.5, 0.0, -1.5, -1.0, 0.0, 0.5, 0.5], dtype=torch.float64)
    hi = torch.tensor([1.5, 2.0, 0.0, 0.0, -1.0, 1.0, 2.0, 0.5], dtype=torch.float64)
    assert ((first[:, 1:] >= lo) & (first[:, 1:] <= hi)).all()


def test_each_copy_equals_an_env_with_its_reference_as_the_only_one():
    env, _ = build("env.batch_size=4", DRAWS)
    env.set_seed(1)
    td = env.reset()
    draws = td["reference_params"]
    singles = []
    for row in draws:
        ref = reference_of(row)
        name = "sine" if isinstance(ref, Sine) else "smooth_step"
        fields = " ".join(f"reference.{k}={getattr(ref, k)!r}" for k in FIELDS[name])
        single, _ = build(f"reference={name}", *fields.split())
        singles.append((single, single.reset()))
    g = torch.Generator().manual_seed(0)
    for _ in range(12):
        action = torch.randn(4, 1, generator=g)
        out = env.step(td.set("action", action))
        for i, (single, std) in enumerate(singles):
            one = single.step(std.set("action", action[i : i + 1]))
            for key in ("observation", "state", "reward", "episode_return"):
                got, want = out["next", key][i], one["next", key][0]
                assert torch.allclose(got.double(), want.double(), atol=1e-12, rtol=0), key
            singles[i] = (single, one["next"].clone())
        td = out["next"].clone()
        assert torch.equal(td["reference_params"], draws)  # one draw per episode


def test_a_partial_reset_redraws_only_the_reset_copies():
    env, _ = build("env.batch_size=4", DRAWS)
    td = env.reset()
    td = env.step(td.set("action", torch.zeros(4, 1)))["next"].clone()
    mask = torch.tensor([True, False, False, True])
    out = env.reset(td.clone().set("_reset", mask.unsqueeze(-1)))
    assert torch.equal(out["reference_params"][~mask], td["reference_params"][~mask])
    assert not torch.equal(out["reference_params"][mask], td["reference_params"][mask])


@pytest.mark.parametrize(
    ("node", "key"),
    [
        ({"square": {}}, r"env\.reference_draws\.square: unknown reference"),
        ({"sine": {"freq": [1, 2]}}, r"env\.reference_draws\.sine\.freq: not a scalar field"),
        ({"sine": {"omega": [2, 1]}}, r"env\.reference_draws\.sine\.omega=\[2, 1\]"),
        ({"sine": {"weight": 0}}, r"env\.reference_draws\.sine\.weight=0"),
        ({"smooth_step": {"width": [0, 1]}}, r"env\.reference_draws\.smooth_step\.width"),
        ({"sum_of_sines": {}}, r"env\.reference_draws\.sum_of_sines"),
        ({"design": {"omega": [1, 2]}}, r"env\.reference_draws\.design\.omega: .* only a weight"),
        ({"design": {"weight": -1}}, r"env\.reference_draws\.design\.weight=-1"),
    ],
)
def test_bad_draws_name_the_key(node, key):
    with pytest.raises(ConfigError, match=key):
        make_reference_family(node, Sine())


def test_design_member_is_the_run_reference_at_its_weight():
    """`design` draws the run's own reference unchanged, with probability weight / Σ weights;
    the other members still draw from their ranges."""
    run = Sine(amplitude=1.0, omega=1.0, phase=0.0, offset=-1.0)  # the paper's y = sin t − 1
    family = make_reference_family(
        {"design": {"weight": 3.0}, "sine": {"amplitude": [0.5, 1.5], "omega": [0.5, 2.0]}}, run
    )
    draws = family.draw(4000, torch.Generator().manual_seed(0), torch.float64)
    design = draws[:, 0] == 0
    assert abs(design.double().mean().item() - 0.75) < 0.03
    reference = family.reference(draws)
    t = torch.linspace(0.0, 7.0, 4000, dtype=torch.float64)
    got = reference.derivatives(t, 2)
    expected = torch.stack([torch.sin(t) - 1.0, torch.cos(t), -torch.sin(t)], dim=-1)
    assert torch.allclose(got[design], expected[design], atol=1e-12)
    assert not torch.allclose(got[~design], expected[~design], atol=1e-3)


def test_training_with_drawn_references_records_them_in_policy_json(tmp_path):
    cfg = compose_config("train", ["+exp=smoke", "env.batch_size=2", DRAWS], tmp_path / "run")
    metrics = train(cfg)
    assert metrics["episodes"] >= 3
    meta = json.loads((tmp_path / "run" / "policy.json").read_text())
    assert meta["reference_draws"]["smooth_step"]["weight"] == 0.5
    assert meta["reference_draws"]["sine"]["omega"] == [0.5, 2.0]
