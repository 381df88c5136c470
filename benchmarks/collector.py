"""Why the trainer steps the env in a plain loop: per-step cost of a TorchRL Collector
(frames_per_batch = B, one update per step as in Algorithm 1) vs env.step_and_maybe_reset, same
process, same policy (the paper's actor with OU noise), interleaved repeats. On wall time
(time.perf_counter), the clock of the committed figures (docs/training.md); a loop comparison,
not an env-step rate (those are benchmarks/envstep.py's). Writes <out>/collector.json.

    python -m benchmarks.collector [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

import torch
from torchrl.collectors import Collector
from torchrl.envs import InitTracker, TransformedEnv
from torchrl.envs.utils import ExplorationType, set_exploration_type

from benchmarks.agent import paper_config
from benchmarks.record import DEFAULT_OUT, machine, write_result
from rlsmc.agent.components import make_actor, make_exploration
from rlsmc.sim.physics import make_loop, make_physics
from rlsmc.training.env import make_env

STEPS, REPEATS = 140, 5


def build():
    cfg = paper_config()
    physics = make_physics(cfg)
    env = TransformedEnv(make_env(cfg.env, make_loop(cfg, physics)), InitTracker())
    actor = make_actor(cfg.actor, env, physics.smc.a.tolist(), list(cfg.env.features))
    return env, make_exploration(cfg.exploration, actor, env)


def plain(env, explore) -> float:
    td = env.reset()
    t0 = time.perf_counter()
    for _ in range(STEPS):
        with torch.no_grad(), set_exploration_type(ExplorationType.RANDOM):
            td = explore(td)
        _, td = env.step_and_maybe_reset(td)
    return (time.perf_counter() - t0) / STEPS


def collector(env, explore) -> float:
    coll = Collector(env, explore, frames_per_batch=1, total_frames=STEPS + 1)
    it = iter(coll)
    next(it)  # start-up excluded
    t0 = time.perf_counter()
    for _ in range(STEPS):
        next(it)
    dt = (time.perf_counter() - t0) / STEPS
    coll.shutdown()
    return dt


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="folder of collector.json")
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    load_before = os.getloadavg()
    env, explore = build()
    a, b = [], []
    for _ in range(REPEATS):  # interleaved, so load affects both alike
        a.append(plain(env, explore))
        b.append(collector(env, explore))
    med_a, med_b = statistics.median(a), statistics.median(b)
    result = {
        "plain_step_ms": {"median": med_a * 1e3, "min": min(a) * 1e3, "max": max(a) * 1e3},
        "collector_step_ms": {"median": med_b * 1e3, "min": min(b) * 1e3, "max": max(b) * 1e3},
        "collector_vs_plain_step": med_b / med_a,
        "steps": STEPS,
        "repeats": REPEATS,
        "machine": machine(load_before),
    }
    write_result(args.out, "collector.json", result)
    json.dump(result, sys.stdout, indent=2)


if __name__ == "__main__":
    main()
