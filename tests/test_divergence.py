"""Divergence: a violently mismatched plant blows up in every episode; each such episode ends,
is counted (metrics.json and TensorBoard), and nothing non-finite reaches the replay buffer, the
weights or the optimisers; training runs to the end. Each diverged episode is announced on stderr
(the first few, then a count)."""

from __future__ import annotations

import json
import math
import re

import pytest
import torch
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

from rlsmc.evaluation.policy_io import load_policy
from rlsmc.training.divergence import SHOWN
from rlsmc.training.trainer import train

EPISODES = 12
CASES = {
    # x2' = (… + u)/m with m = 1e-4: RK4 overflows to NaN within the first sample.
    "nan_at_once": ["plant.truth.m=1e-4"],
    # x1'' ≈ 3750·x1: finite for two samples, then NaN inside the third.
    "nan_mid_episode": ["plant.truth.k=-3000", "plant.truth.b=0", "env.bound=null"],
    # the same growth stopped by |x| > divergence_bound while still finite.
    "out_of_bound": [
        "plant.truth.k=-3000",
        "plant.truth.b=0",
        "env.bound=null",
        "env.divergence_bound=10",
    ],
}


def _floats(obj, where=""):
    """Every floating tensor in a nested checkpoint structure, with its path."""
    if isinstance(obj, torch.Tensor):
        if obj.is_floating_point():
            yield where, obj
    elif isinstance(obj, dict):
        for k, v in obj.items():
            yield from _floats(v, f"{where}.{k}")
    elif isinstance(obj, list | tuple):
        for i, v in enumerate(obj):
            yield from _floats(v, f"{where}[{i}]")


WARNING = re.compile(
    r"rlsmc: warning: episode (\d+) \(env copy (\d+)\) diverged at step (\d+) "
    r"\(state not finite or \|x\| > env\.divergence_bound=(\S+)\); the transition was "
    r"stored finite"
)


@pytest.mark.parametrize("case", list(CASES))
def test_training_survives_a_diverging_plant(case, make_cfg, tmp_path, capsys):
    cfg = make_cfg("+exp=smoke", f"trainer.episodes={EPISODES}", *CASES[case])
    metrics = train(cfg)
    err = capsys.readouterr().err.splitlines()
    run = tmp_path / "run"

    assert metrics["episodes"] == EPISODES
    assert metrics["diverged_episodes"] == EPISODES  # every episode blows up within 10 samples
    assert metrics["env_steps"] <= 3 * EPISODES  # … and ends at once when it does
    if case == "nan_at_once":
        assert metrics["env_steps"] == EPISODES
    assert metrics["updates"] > 0 and metrics["skipped_updates"] == 0
    assert json.loads((run / "metrics.json").read_text())["diverged_episodes"] == EPISODES

    acc = EventAccumulator(str(run / "tb"))
    acc.Reload()
    counts = [e.value for e in acc.Scalars("train/diverged_episodes")]
    assert counts == [float(i) for i in range(1, EPISODES + 1)]

    ckpt = torch.load(run / "checkpoint.pt", weights_only=True)
    for part in ("loss", "opt_actor", "opt_critic", "explore", "buffer", "carrier"):
        tensors = list(_floats(ckpt[part]))
        assert tensors, part
        for where, t in tensors:
            assert torch.isfinite(t).all(), f"{part}{where}"
    storage = ckpt["buffer"]["_storage"]["_storage"]
    held = ckpt["buffer"]["_storage"]["_len"]
    assert held == metrics["env_steps"]  # every transition stored, made finite, none dropped
    bound = cfg.env.divergence_bound
    assert storage["next.observation"][:held].abs().max() <= 2 * bound  # e = x - x̂, |x| <= bound

    policy, _ = load_policy(run, list(cfg.env.features))
    assert torch.isfinite(policy(torch.randn(64, 2) * 100)).all()

    # announced: the first SHOWN episodes one line each, then that the rest are counted
    warnings = [line for line in err if line.startswith("rlsmc: warning:")]
    assert len(warnings) == SHOWN + 2
    steps = []
    for k, line in enumerate(warnings[:SHOWN]):
        found = WARNING.fullmatch(line)
        assert found, line
        episode, copy, step, bound = found.groups()
        assert (int(episode), int(copy), float(bound)) == (k + 1, 0, cfg.env.divergence_bound)
        steps.append(int(step))
    if case == "nan_at_once":  # NaN within the first sample
        assert steps == [1] * SHOWN
    if case == "nan_mid_episode":  # finite for two samples, NaN inside the third
        assert steps == [3] * SHOWN
    assert warnings[SHOWN] == "rlsmc: warning: further diverged episodes are counted, not shown"
    assert warnings[-1] == (
        f"rlsmc: warning: {EPISODES - SHOWN} more episodes diverged ({EPISODES} in all; "
        "metrics.json: diverged_episodes)"
    )


def test_each_env_copy_and_episode_is_named(make_cfg, capsys):
    """Three copies diverge in the same first sample: episodes 1-3 are copies 0-2."""
    cfg = make_cfg("+exp=smoke", "trainer.episodes=3", "env.batch_size=3", *CASES["nan_at_once"])
    train(cfg)
    found = [WARNING.fullmatch(line) for line in capsys.readouterr().err.splitlines()]
    named = [tuple(int(v) for v in m.groups()[:3]) for m in found if m]
    assert named == [(1, 0, 1), (2, 1, 1), (3, 2, 1)]


def test_a_run_that_does_not_diverge_warns_nothing(make_cfg, capsys):
    train(make_cfg("+exp=smoke", "trainer.episodes=2"))
    assert "warning" not in capsys.readouterr().err


@pytest.mark.parametrize("case", ["nan_at_once", "out_of_bound"])
def test_evaluation_rollouts_handle_divergence_as_training_does(case):
    """The evaluation rollout runs THE transition: a diverging copy is flagged from the sample it
    diverged at, held finite at the bound from then on, and its metrics are finite."""
    from hydra import compose, initialize_config_dir

    from rlsmc.evaluation.rollout import make_tolerances, rollout_batch, start_metrics
    from rlsmc.sim.physics import make_loop, make_physics

    conf = str(__import__("pathlib").Path(__file__).resolve().parents[1] / "conf")
    with initialize_config_dir(config_dir=conf, version_base="1.3"):
        cfg = compose("train", overrides=["+exp=paper", *CASES[case]])
    loop = make_loop(cfg, make_physics(cfg))
    x0 = torch.tensor([[0.0, 0.0], [2.0, -1.0]], dtype=torch.float64)
    traj = rollout_batch(loop, lambda obs: obs.new_zeros(obs.shape[0]), x0, None, 70, cfg.env)
    for name, value in traj.items():
        if value.is_floating_point():
            assert torch.isfinite(value).all(), name
    flags = traj["diverged"]
    assert flags[:, -1].all() and not flags[:, 0].any()
    k = int(flags[0].float().argmax())  # first row flagged: the state there is held
    assert (traj["x"][0, k:] == traj["x"][0, k]).all()
    assert (traj["x"][0, k].abs() <= float(cfg.env.divergence_bound)).all()
    tol = make_tolerances(cfg.eval)
    m = start_metrics(loop, {key: v[:1] for key, v in traj.items()}, tol)
    assert m["diverged"] is True and all(map(math.isfinite, m["rms_e"]))
