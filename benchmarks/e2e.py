"""End-to-end (issue 6, item 3): training samples per second of `+exp=paper` (short budget)
against Stable-Baselines3's DDPG on the same plant with same-size networks, interleaved in one
process; and the share of the loop's wall time that is not the update."""

from __future__ import annotations

import tempfile
import time

import numpy as np
import torch
from omegaconf import open_dict

from benchmarks.agent import paper_config
from benchmarks.timing import summary
from rlsmc.sim.physics import make_loop, make_physics
from rlsmc.training.trainer import train


def pipeline_run(episodes: int, overrides: list[str] = ()) -> dict:
    cfg = paper_config(
        [
            f"trainer.episodes={episodes}",
            "trainer.eval_every=0",
            "trainer.checkpoint_every=0",
            "trainer.progress=false",
            "figures.write=false",
            *overrides,
        ]
    )
    with tempfile.TemporaryDirectory() as out:
        with open_dict(cfg):
            cfg.paths.output_dir = out
        m = train(cfg)
    loop = m["loop_time_s"]
    return {
        "samples_per_s_cpu": m["env_steps"] / loop["cpu"],
        "samples_per_s_wall": m["env_steps"] / loop["wall"],
        "non_update_share": 1 - m["time_split_s"]["update"] / loop["wall"],
        "env_share": m["time_split_s"]["env"] / loop["wall"],
    }


def _sb3_model(seed: int = 0):
    from stable_baselines3 import DDPG
    from stable_baselines3.common.noise import OrnsteinUhlenbeckActionNoise

    from rlsmc.training.gym_env import PlantGym

    cfg = paper_config()
    env = PlantGym(make_loop(cfg, make_physics(cfg)), cfg.env)
    sigma = float(cfg.exploration.sigma)
    # Same sizes: actor 3x512 + 64 (559k weights, as ours); SB3's critic is one MLP on
    # [s, a]: 8x512 gives 1.84M weights like the two-branch critic.
    return DDPG(
        "MlpPolicy",
        env,
        learning_rate=float(cfg.optim.actor_lr),
        buffer_size=int(cfg.buffer.capacity),
        learning_starts=int(cfg.trainer.warmup_steps),
        batch_size=int(cfg.buffer.batch_size),
        tau=float(cfg.optim.tau),
        gamma=float(cfg.loss.gamma),
        train_freq=1,
        gradient_steps=1,
        action_noise=OrnsteinUhlenbeckActionNoise(mean=np.zeros(1), sigma=np.full(1, sigma)),
        policy_kwargs={"net_arch": {"pi": [512, 512, 512, 64], "qf": [512] * 8}},
        device="cpu",
        seed=seed,
        verbose=0,
    )


def sb3_run(steps: int) -> dict:
    model = _sb3_model()
    c0, w0 = time.process_time(), time.perf_counter()
    model.learn(total_timesteps=steps)
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    torch.set_num_threads(1)
    return {"samples_per_s_cpu": steps / cpu, "samples_per_s_wall": steps / wall}


def param_counts() -> dict:
    from benchmarks.agent import make_agent

    model = _sb3_model()
    agent = make_agent(paper_config(), fill=70)

    def count(m):
        return sum(p.numel() for p in m.parameters())

    return {
        "ours": {"actor": count(agent.actor), "critic": count(agent.critic)},
        "sb3": {"actor": count(model.actor), "critic": count(model.critic)},
    }


def bench_e2e(repeats: int, episodes: int, variants: dict[str, list[str]]) -> dict:
    """Each repeat runs every pipeline variant then SB3 with as many env steps (70/episode)."""
    runs: dict[str, list[dict]] = {name: [] for name in variants} | {"sb3": []}
    steps = 70 * episodes
    for _ in range(repeats):
        for name, overrides in variants.items():
            runs[name].append(pipeline_run(episodes, overrides))
        runs["sb3"].append(sb3_run(steps))
    out: dict = {"env_steps_per_run": steps, "repeats": repeats}
    for name, rs in runs.items():
        out[name] = {k: summary([r[k] for r in rs]) for k in rs[0]}
    for name in variants:
        out[name]["speedup_vs_sb3"] = summary(
            [
                a["samples_per_s_cpu"] / b["samples_per_s_cpu"]
                for a, b in zip(runs[name], runs["sb3"], strict=True)
            ]
        )
    out["params"] = param_counts()
    out["measure"] = (
        "samples/s from process CPU time (time.process_time) of the training loop / learn(), "
        "torch 1 thread; wall beside it; non_update_share from wall time"
    )
    return out
