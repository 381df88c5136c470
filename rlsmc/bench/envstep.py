"""Env step cost (issue 6, item 2): plant-samples per second of the batched coupled plants (one
sample = ts of the pair, 10 RK4 substeps, laws per substep), eager and env.compile=true, float64
and float32; and float32's error against float64."""

from __future__ import annotations

import time

import torch

from rlsmc.bench.agent import paper_config
from rlsmc.bench.timing import interleaved, summary
from rlsmc.sim.physics import make_loop, make_physics


def _loop(dtype: str, compile: bool):
    cfg = paper_config(
        [f"env.dtype={dtype}", f"env.compile={str(compile).lower()}", "env.substeps=10"]
    )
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


def bench_env(repeats: int, compile: bool = True) -> dict:
    results: dict = {"rates": {}, "compile_s": {}}
    for batch, steps in ((1, 100), (64, 50), (4096, 5)):
        fns, compile_s = {}, {}
        for dtype in ("float64", "float32"):
            fns[f"eager_{dtype}"] = _runner(_loop(dtype, False), batch, steps)
            if compile and dtype == "float64":  # the contract's dtype (each compile is minutes)
                loop = _loop(dtype, True)
                t0 = time.perf_counter()
                _runner(loop, batch, 1)()  # the compilation (cached on disk by inductor)
                compile_s[dtype] = time.perf_counter() - t0
                fns[f"compiled_{dtype}"] = _runner(loop, batch, steps)
        samples = interleaved(fns, repeats, 1, warmup=1)
        results["rates"][str(batch)] = {
            name: summary([batch * steps / c for c in s["cpu_s"]]) for name, s in samples.items()
        }
        results["compile_s"][str(batch)] = compile_s
    results["float32_vs_float64"] = accuracy()
    results["measure"] = "plant-samples/s from per-thread CPU time, torch 1 thread"
    results["repeats"] = repeats
    return results
