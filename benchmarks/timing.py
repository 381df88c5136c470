"""Interleaved timing: every variant is run once per repeat, in turn, so a drift of the machine's
load hits all of them alike. The one clock of the micro-benchmarks is CLOCK, per-thread CPU
time (time.thread_time, torch at 1 thread): it holds on a loaded machine; wall time is kept
beside it."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable

CLOCK = time.thread_time


def summary(values: list[float]) -> dict[str, float]:
    return {"median": statistics.median(values), "min": min(values), "max": max(values)}


def interleaved(
    variants: dict[str, Callable[[], object]], repeats: int, calls: int, warmup: int = 3
) -> dict[str, dict]:
    """Per-call seconds of each variant: {name: {"cpu_s": [...], "wall_s": [...]}} (one entry per
    repeat, each the mean over `calls` calls)."""
    for fn in variants.values():
        for _ in range(warmup):
            fn()
    out = {name: {"cpu_s": [], "wall_s": []} for name in variants}
    for _ in range(repeats):
        for name, fn in variants.items():
            c0, w0 = CLOCK(), time.perf_counter()
            for _ in range(calls):
                fn()
            out[name]["cpu_s"].append((CLOCK() - c0) / calls)
            out[name]["wall_s"].append((time.perf_counter() - w0) / calls)
    return out


def ratio(samples: dict[str, dict], num: str, den: str, key: str = "cpu_s") -> dict[str, float]:
    """num / den per repeat (paired: the two ran back to back), summarised."""
    return summary([a / b for a, b in zip(samples[num][key], samples[den][key], strict=True)])


def ms(samples: dict[str, dict]) -> dict[str, dict]:
    """Milliseconds per call, CPU and wall, each summarised."""
    return {
        name: {k[:-2] + "_ms": summary([v * 1e3 for v in vals]) for k, vals in s.items()}
        for name, s in samples.items()
    }
