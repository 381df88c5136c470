"""The gymnasium env (rlsmc/training/gym_env.py) is the TorchRL env at B = 1: the same starts
(x0, x̂0, box), truth randomisation, observation, reward, bound, horizon and divergence, because
both run THE transition (rlsmc/sim/transition.py); and it passes gymnasium's own checker."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch
from hydra import compose, initialize_config_dir

gym = pytest.importorskip("gymnasium")

from rlsmc.sim.physics import make_loop, make_physics  # noqa: E402
from rlsmc.training.env import make_env  # noqa: E402
from rlsmc.training.gym_env import PlantGym  # noqa: E402

CONF = Path(__file__).resolve().parents[1] / "conf"
EVERYTHING = [
    "+exp=paper_improved",
    "env.x0_low=[-2,-2]",
    "env.x0_high=[2,2]",
    "env.xhat0=[0.5,0]",
    "uncertainty=randomise",
    "env.bound_on=return",
    "env.q_u=0.1",
]


def _both(*overrides: str, seed: int = 7):
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = compose("train", overrides=list(overrides))
    loop = make_loop(cfg, make_physics(cfg))
    env = make_env(cfg.env, loop)
    env.set_seed(seed)
    return PlantGym(loop, cfg.env), env


def _episodes(gym_env, env, actions, seed: int = 7):
    """Step both envs with the same actions; return both sequences of (obs, reward, flags)."""
    ours, theirs = [], []
    obs, _ = gym_env.reset(seed=seed)
    td = env.reset()
    ours.append(obs)
    theirs.append(td["observation"][0].numpy())
    for u1 in actions:
        obs, reward, terminated, truncated, _ = gym_env.step(np.array([u1], np.float32))
        step_td, td = env.step_and_maybe_reset(td.set("action", torch.tensor([[u1]])))
        nxt = step_td["next"]
        ours.append((obs, reward, terminated, truncated))
        theirs.append(
            (
                nxt["observation"][0].numpy(),
                float(nxt["reward"]),
                bool(nxt["terminated"]),
                bool(nxt["truncated"]),
            )
        )
        if terminated or truncated:
            break
    return ours, theirs


def test_passes_gymnasiums_env_checker():
    from gymnasium.utils.env_checker import check_env

    gym_env, _ = _both(*EVERYTHING)
    check_env(gym_env, skip_render_check=True)


REFERENCES = [
    "+env.reference_draws={sine: {amplitude: [0.5, 1.8], omega: [0.5, 2.2]},"
    " smooth_step: {weight: 0.5, end: [-1, 1]}}",
    "env.features=[e,x,x_hat,ref,u_hat]",
]


@pytest.mark.parametrize("extra", [[], REFERENCES], ids=["run_reference", "reference_draws"])
def test_same_episode_as_the_torchrl_env_with_box_xhat0_randomisation_and_return_bound(extra):
    gym_env, env = _both(*EVERYTHING, *extra)
    ours, theirs = _episodes(gym_env, env, [0.3 * np.sin(k) for k in range(80)])
    np.testing.assert_array_equal(ours[0], theirs[0])  # the drawn start and truth
    assert len(ours) == len(theirs) > 3
    for (o, r, te, tr), (o2, r2, te2, tr2) in zip(ours[1:], theirs[1:], strict=True):
        np.testing.assert_allclose(o, o2, rtol=0, atol=1e-6)
        assert r == pytest.approx(r2, rel=1e-6, abs=1e-7)
        assert (te, tr) == (te2, tr2)


def test_box_starts_differ_per_episode_and_xhat0_is_fixed():
    gym_env, _ = _both(*EVERYTHING)
    starts = []
    for seed in (None, None, None):
        gym_env.reset(seed=seed)
        starts.append(gym_env.X[0].clone())
    x0s = torch.stack([s[0] for s in starts])
    assert len({tuple(x.tolist()) for x in x0s}) == 3
    assert ((x0s >= -2) & (x0s <= 2)).all()
    for s in starts:
        assert s[1].tolist() == [0.5, 0.0]


@pytest.mark.parametrize(
    "overrides",
    [["plant.truth.m=1e-4"], ["plant.truth.k=-3000", "plant.truth.b=0", "env.divergence_bound=10"]],
    ids=["nan", "out_of_bound"],
)
def test_a_diverging_plant_terminates_finitely(overrides):
    gym_env, _ = _both("+exp=paper", "env.bound=null", *overrides)
    gym_env.reset(seed=0)
    for _ in range(70):
        obs, reward, terminated, truncated, info = gym_env.step(np.array([0.0], np.float32))
        assert np.isfinite(obs).all() and np.isfinite(reward)
        if terminated:
            break
    assert terminated and info["diverged"] and not truncated
