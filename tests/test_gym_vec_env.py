"""The batched SB3 VecEnv (rlsmc/training/gym_vec_env.py) against SB3's own DummyVecEnv of
PlantGyms, one copy each, same seed and actions: the same observations, rewards, episode ends,
terminal observations and truncation flags, through several auto-resets (box starts, truth
randomisation and a step bound, so episodes end at different samples)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
from stable_baselines3.common.vec_env import DummyVecEnv

from rlsmc.sim.physics import make_loop, make_physics
from rlsmc.training.env import make_env
from rlsmc.training.gym_env import PlantGym
from rlsmc.training.gym_vec_env import BatchedPlantVecEnv

OVERRIDES = [
    "+exp=smoke",
    "env.features=[e,x,ref]",
    "env.x0_low=[-2,-2]",
    "env.x0_high=[2,2]",
    "env.horizon=12",
    "env.bound=-1",
    "uncertainty=randomise",
    "uncertainty.randomise.m=[0.7,0.9]",
]


def test_same_steps_as_sb3s_dummy_vec_env(make_cfg):
    cfg = make_cfg(*OVERRIDES)
    loop = make_loop(cfg, make_physics(cfg), compile=False)
    ours = BatchedPlantVecEnv(make_env(cfg.env, loop), action_bound=5.0)
    theirs = DummyVecEnv([lambda: PlantGym(loop, cfg.env, action_bound=5.0)])
    ours.seed(7)
    theirs.seed(7)
    np.testing.assert_allclose(ours.reset(), theirs.reset(), rtol=1e-6, atol=1e-6)
    actions = np.random.default_rng(0).uniform(-3, 3, size=(80, 1, 1)).astype(np.float32)
    ends = truncations = 0
    for a in actions:
        ours.step_async(a)
        theirs.step_async(a)
        o1, r1, d1, i1 = ours.step_wait()
        o2, r2, d2, i2 = theirs.step_wait()
        np.testing.assert_allclose(o1, o2, rtol=1e-5, atol=1e-5)
        np.testing.assert_allclose(r1, r2, rtol=1e-5, atol=1e-5)
        assert (d1 == d2).all()
        if d1[0]:
            ends += 1
            truncations += i1[0]["TimeLimit.truncated"]
            assert i1[0]["TimeLimit.truncated"] == i2[0]["TimeLimit.truncated"]
            np.testing.assert_allclose(
                i1[0]["terminal_observation"], i2[0]["terminal_observation"], rtol=1e-5, atol=1e-5
            )
            assert i1[0]["episode_return"] == pytest.approx(i2[0]["episode_return"], rel=1e-5)
    assert ends >= 4 and 0 < truncations < ends  # both kinds of episode end were compared
