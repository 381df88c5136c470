"""Per-copy references and truths in one batched rollout (the sim layer under the suites): each
copy equals a loop built from the config with that reference / truth as its only one."""

from __future__ import annotations

import pytest
import torch

from rlsmc.dynamics.reference import batch_references
from rlsmc.evaluation.rollout import rollout
from rlsmc.sim.physics import make_loop, make_physics

from .conftest import compose_config

F64 = torch.float64
# the policy sees the reference and x̂ one sample ahead: observe must use the copy's own
FEATURES = ["e", "ref", "x_hat_next"]
KEYS = ("x", "x_hat", "ref", "e", "sigma", "sigma_hat", "u_hat", "u1", "u", "reward")
REFERENCES = [
    [],
    ["reference.amplitude=1.5"],
    ["reference.omega=2.0", "reference.phase=0.3"],
    ["reference=smooth_step"],
    ["reference=constant", "reference.value=0.5"],
    ["reference=sum_of_sines"],
]
PLANTS = [
    [],
    ["plant.truth.m=0.68"],
    ["plant.truth.c_quad=2.86", "plant.truth.b=1.05"],
    ["plant.mismatch=0.5"],
]
STARTS = [[0.0, 0.0], [2.0, -1.0], [-1.0, 0.5], [0.5, 1.5], [-1.75, -0.25], [1.0, 0.0]]


def policy(obs: torch.Tensor) -> torch.Tensor:
    """A fixed, non-zero u1 of the observation [e1, e2, y, y', y'', x̂1(t + ts), x̂2(t + ts)]."""
    u1 = 0.8 * obs[:, 0] - 0.5 * obs[:, 1] + 0.3 * obs[:, 2] - 0.1 * obs[:, 3]
    return u1 + 0.2 * obs[:, 5] - 0.1 * obs[:, 6]


def roll(loop, x0, horizon=25, **per_copy):
    x0 = torch.tensor(x0, dtype=F64)
    return rollout(loop, policy, x0, x0.clone(), horizon, FEATURES, [1.0, 1.0], 0.01, **per_copy)


def assert_rows_equal(batched, singles):
    for i, single in enumerate(singles):
        for key in KEYS:
            got, want = batched[key][i], single[key][0]
            assert torch.allclose(got, want, atol=1e-12, rtol=0), (i, key)


def cfg_of(*overrides):
    return compose_config("train", ["+exp=paper", f"env.features={FEATURES}", *overrides])


@pytest.mark.parametrize("law", ["nominal", "oracle", "boundary_layer", "super_twisting"])
def test_per_copy_references_equal_loops_built_with_that_reference(law):
    base = cfg_of()
    loop = make_loop(base, make_physics(base), law=law, compile=False)
    singles, refs = [], []
    for x0, overrides in zip(STARTS, REFERENCES, strict=True):
        cfg = cfg_of(*overrides)
        physics = make_physics(cfg)
        refs.append(physics.reference)
        singles.append(roll(make_loop(cfg, physics, law=law, compile=False), [x0]))
    batched = roll(loop, STARTS, reference=batch_references(refs, F64))
    assert_rows_equal(batched, singles)
    # and the per-copy reference really differs from the designed one
    plain = roll(loop, STARTS)
    assert not torch.allclose(plain["ref"][3], batched["ref"][3])


@pytest.mark.parametrize("law", ["nominal", "oracle"])
def test_per_copy_truths_equal_loops_built_with_that_truth(law):
    """The oracle (the SMC designed on the truth) uses each copy's own truth."""
    base = cfg_of()
    loop = make_loop(base, make_physics(base), law=law, compile=False)
    singles, truths = [], []
    for x0, overrides in zip(STARTS, PLANTS, strict=False):
        cfg = cfg_of(*overrides)
        physics = make_physics(cfg)
        truths.append(physics.true)
        singles.append(roll(make_loop(cfg, physics, law=law, compile=False), [x0]))
    batched = roll(loop, STARTS[: len(PLANTS)], stacked=loop.with_truths(truths))
    assert_rows_equal(batched, singles)


def test_without_per_copy_arguments_nothing_changes():
    cfg = cfg_of()
    loop = make_loop(cfg, make_physics(cfg), law="oracle", compile=False)
    plain = roll(loop, STARTS)
    same = roll(
        loop,
        STARTS,
        stacked=loop.with_truths([loop.true] * len(STARTS)),
        reference=batch_references([loop.smc.reference] * len(STARTS), F64),
    )
    for key in KEYS:
        assert torch.equal(plain[key], same[key]), key
