"""Env step cost (issue 6, item 2): plant-samples per second of the batched coupled plants (one
sample = ts of the pair, 10 RK4 substeps, the laws per substep; paper plant, u1 = 0) through
CoupledPlants.step eager in float64 and float32, with env.compile=true in float64, and through
the TorchRL env (CoupledPlantEnv.step: TensorDicts and specs around the same step); and
float32's error against float64. On the one clock of benchmarks/timing.py (per-thread CPU
time, torch 1 thread), every variant interleaved per repeat.

    python -m benchmarks.envstep [--repeats 5] [--no-compile] [--out DIR]   # DIR/env.json
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import torch

from benchmarks.agent import paper_config
from benchmarks.record import DEFAULT_OUT, machine, machine_line, write_result
from benchmarks.timing import interleaved, summary
from rlsmc.sim.physics import make_loop, make_physics
from rlsmc.training.env import make_env

# batch size -> samples per timed call
BATCHES = {1: 100, 64: 50, 4096: 5}
ENV_BATCHES = (1, 64)  # through CoupledPlantEnv.step (its overhead is per call, not per copy)


def _config(dtype: str, compile: bool, *more: str):
    return paper_config(
        [f"env.dtype={dtype}", f"env.compile={str(compile).lower()}", "env.substeps=10", *more]
    )


def _loop(dtype: str, compile: bool):
    cfg = _config(dtype, compile)
    return make_loop(cfg, make_physics(cfg))


def _start(batch: int, dtype: torch.dtype):
    g = torch.Generator().manual_seed(0)
    X = (4 * torch.rand(batch, 2, 2, generator=g, dtype=torch.float64) - 2).to(dtype)
    return torch.zeros(batch, dtype=dtype), X, torch.zeros(batch, dtype=dtype)


def _runner(loop, batch: int, steps: int):
    t0, X0, u1 = _start(batch, loop.dtype)

    def run() -> None:
        t, X = t0, X0
        for _ in range(steps):
            t, X = loop.step(t, X, u1)

    return run


def _env_runner(batch: int, steps: int):
    """`steps` samples of CoupledPlantEnv.step from its reset (float64, eager, u1 = 0)."""
    cfg = _config("float64", False, f"env.batch_size={batch}")
    env = make_env(cfg.env, make_loop(cfg, make_physics(cfg)))
    action = torch.zeros(batch, 1)

    def run() -> None:
        td = env.reset()
        for _ in range(steps):
            td = env.step(td.set("action", action))["next"]

    return run


def accuracy(batch: int = 256, samples: int = 70) -> dict:
    """max |x_f32 − x_f64| over a 7 s episode (u1 = 0, starts in [−2, 2]²), and relative to the
    state's max magnitude."""
    loops = {d: _loop(d, False) for d in ("float64", "float32")}
    out = {}
    for name, loop in loops.items():
        t, X, u1 = _start(batch, loop.dtype)
        for _ in range(samples):
            t, X = loop.step(t, X, u1)
        out[name] = X.double()
    err = (out["float32"] - out["float64"]).abs().max().item()
    return {
        "max_abs_error_after_7s": err,
        "relative_to_max_state": err / out["float64"].abs().max().item(),
        "batch": batch,
        "samples": samples,
    }


def bench_env(repeats: int, compile: bool = True, batches: dict[int, int] = BATCHES) -> dict:
    """{"rates": {B: {variant: plant-samples/s summary}}, "compile_s", "float32_vs_float64"}."""
    results: dict = {"rates": {}, "compile_s": {}}
    for batch, steps in batches.items():
        fns, compile_s = {}, {}
        for dtype in ("float64", "float32"):
            fns[f"eager_{dtype}"] = _runner(_loop(dtype, False), batch, steps)
            if compile and dtype == "float64":  # the contract's dtype (each compile is minutes)
                loop = _loop(dtype, True)
                t0 = time.perf_counter()
                _runner(loop, batch, 1)()  # the compilation (cached on disk by inductor)
                compile_s[dtype] = time.perf_counter() - t0
                fns[f"compiled_{dtype}"] = _runner(loop, batch, steps)
        if batch in ENV_BATCHES:
            fns["env_float64"] = _env_runner(batch, steps)
        samples = interleaved(fns, repeats, 1, warmup=1)
        results["rates"][str(batch)] = {
            name: summary([batch * steps / c for c in s["cpu_s"]]) for name, s in samples.items()
        }
        results["compile_s"][str(batch)] = compile_s
    results["float32_vs_float64"] = accuracy()
    results["measure"] = (
        "plant-samples/s from per-thread CPU time (time.thread_time), torch 1 thread; "
        "env_float64: through CoupledPlantEnv.step (eager), the others CoupledPlants.step"
    )
    results["repeats"] = repeats
    return results


def table(results: dict) -> str:
    """Markdown: one row per variant, one column per batch size (— where not measured)."""
    rates = results["rates"]
    names = list(dict.fromkeys(n for r in rates.values() for n in r))
    lines = [
        "| plant-samples/s (CPU time, median) | " + " | ".join(f"B = {b}" for b in rates) + " |",
        "|---|" + "---:|" * len(rates),
    ]
    for name in names:
        cells = [f"{r[name]['median']:.3g}" if name in r else "—" for r in rates.values()]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--no-compile", action="store_true", help="skip env.compile=true")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="folder of env.json")
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    load_before = os.getloadavg()
    results = bench_env(args.repeats, not args.no_compile)
    results["machine"] = machine(load_before)
    path = write_result(args.out, "env.json", results)
    print(table(results))
    print(machine_line(results["machine"], path))


if __name__ == "__main__":
    main()
