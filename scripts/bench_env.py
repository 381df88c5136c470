"""Benchmark (not a test): plant-samples per second of the coupled plants, and through the env.

One plant-sample is one copy of the pair (original, simplified) advanced by one sample ts, i.e.
`substeps` RK4 steps with the laws recomputed each substep. Measured:
- CoupledPlants.step for B in {1, 64, 4096}, float64 and float32;
- the same through CoupledPlantEnv.step (TensorDict, specs) for B in {1, 64}.
Each figure is the median of --repeats timed runs (min and max kept). Writes docs/bench/env.json
and prints a markdown table.

    python scripts/bench_env.py [--repeats 5] [--threads 1] [--out docs/bench/env.json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time
from pathlib import Path

import torch
from hydra import compose, initialize_config_dir

from rlsmc.sim.physics import make_loop, make_physics
from rlsmc.training.env import make_env

ROOT = Path(__file__).resolve().parents[1]
TARGET_S = 0.25  # wall time of one timed run


def config(batch: int, dtype: str):
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        return compose(
            "train",
            overrides=[
                "+exp=paper",
                f"env.batch_size={batch}",
                f"env.dtype={dtype}",
                "env.substeps=10",
                "env.integrator=rk4",
                "env.bound=null",
            ],
        )


def plants_runner(batch: int, dtype: str):
    cfg = config(batch, dtype)
    loop = make_loop(cfg, make_physics(cfg))
    g = torch.Generator().manual_seed(0)
    X0 = (torch.rand(batch, 2, 2, generator=g, dtype=torch.float64) - 0.5).to(loop.dtype)
    u1 = torch.zeros(batch, dtype=loop.dtype)

    def run(steps: int) -> None:
        t, X = torch.zeros(batch, dtype=loop.dtype), X0
        for _ in range(steps):
            t, X = loop.step(t, X, u1)

    return run


def env_runner(batch: int, dtype: str):
    cfg = config(batch, dtype)
    env = make_env(cfg.env, make_loop(cfg, make_physics(cfg)))
    action = torch.zeros(batch, 1)

    def run(steps: int) -> None:
        td = env.reset()
        for _ in range(steps):
            td = env.step(td.set("action", action))["next"]

    return run


def measure(run, batch: int, repeats: int) -> dict:
    run(2)  # warm-up
    steps, elapsed = 4, 0.0
    while True:  # calibrate the number of samples per timed run
        start = time.perf_counter()
        run(steps)
        elapsed = time.perf_counter() - start
        if elapsed >= TARGET_S / 4:
            break
        steps *= 4
    steps = max(1, round(steps * TARGET_S / elapsed))
    rates = []
    for _ in range(repeats):
        start = time.perf_counter()
        run(steps)
        rates.append(batch * steps / (time.perf_counter() - start))
    return {
        "steps_per_run": steps,
        "samples_per_s": {
            "median": statistics.median(rates),
            "min": min(rates),
            "max": max(rates),
        },
        "repeats": repeats,
    }


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "bench" / "env.json")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)

    cases = [("CoupledPlants.step", b, d) for d in ("float64", "float32") for b in (1, 64, 4096)]
    cases += [("CoupledPlantEnv.step", b, "float64") for b in (1, 64)]
    load_before = os.getloadavg()
    results = []
    for path, batch, dtype in cases:
        runner = plants_runner if path == "CoupledPlants.step" else env_runner
        result = measure(runner(batch, dtype), batch, args.repeats)
        results.append({"path": path, "batch": batch, "dtype": dtype, **result})
    report = {
        "what": "plant-samples per second: one sample = ts = 0.1 s of the coupled pair, "
        "10 RK4 substeps, nominal law (paper plant)",
        "machine": {
            "platform": platform.platform(),
            "cpu": cpu_model(),
            "cpu_count": os.cpu_count(),
            "python": platform.python_version(),
            "torch": torch.__version__,
            "threads": torch.get_num_threads(),
            "loadavg_1_5_15_before": list(load_before),
            "loadavg_1_5_15_after": list(os.getloadavg()),
        },
        "results": results,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(report, indent=2) + "\n")

    print("| path | B | dtype | samples/s (median) | min | max |")
    print("|---|---:|---|---:|---:|---:|")
    for r in results:
        s = r["samples_per_s"]
        print(
            f"| {r['path']} | {r['batch']} | {r['dtype']} | {s['median']:,.0f} "
            f"| {s['min']:,.0f} | {s['max']:,.0f} |"
        )
    m = report["machine"]
    print(f"\n{m['cpu']}, {m['cpu_count']} CPUs, torch {m['torch']}, {m['threads']} thread(s);")
    print(f"load average before/after: {load_before[0]:.2f} / {m['loadavg_1_5_15_after'][0]:.2f}")
    print(f"written to {args.out}")


if __name__ == "__main__":
    main()
