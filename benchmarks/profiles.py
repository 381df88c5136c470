"""Profiles for the goals not met: what holds each one back (torch.profiler op tables, and
cProfile for the training loop), written to docs/bench/."""

from __future__ import annotations

import cProfile
import io
import os
import pstats
from pathlib import Path

from torch.profiler import ProfilerActivity, profile

from benchmarks.agent import make_agent, paper_config, width
from benchmarks.e2e import pipeline_run
from benchmarks.record import shown


def _ops(fn, calls: int, path: Path, title: str) -> dict:
    fn()
    with profile(activities=[ProfilerActivity.CPU]) as prof:
        for _ in range(calls):
            fn()
    averages = prof.key_averages()
    path.write_text(
        f"{title} ({calls} calls, torch.profiler, self CPU time; load average "
        f"{os.getloadavg()[0]:.1f})\n" + averages.table(sort_by="self_cpu_time_total", row_limit=25)
    )
    total = sum(e.self_cpu_time_total for e in averages) or 1.0
    top = sorted(averages, key=lambda e: e.self_cpu_time_total, reverse=True)[:6]
    return {
        "file": shown(path),
        "top_self_cpu_share": {e.key: e.self_cpu_time_total / total for e in top},
    }


def profile_update(w: int, path: Path) -> dict:
    agent = make_agent(paper_config(width(w)))
    return _ops(agent.update, 10, path, f"pipeline update, batch 70, {w} wide")


def profile_env(path: Path) -> dict:
    from benchmarks.envstep import _loop, _runner

    return _ops(
        _runner(_loop("float64", False), 4096, 2), 3, path, "eager CoupledPlants.step, B = 4096"
    )


def profile_train(path: Path) -> dict:
    prof = cProfile.Profile()
    prof.enable()
    pipeline_run(2)
    prof.disable()
    buf = io.StringIO()
    stats = pstats.Stats(prof, stream=buf).sort_stats("cumulative")
    stats.print_stats(35)
    path.write_text("train(+exp=paper, 2 episodes), cProfile by cumulative time\n" + buf.getvalue())
    top = sorted(stats.stats.items(), key=lambda kv: kv[1][3], reverse=True)
    total = max(v[3] for _, v in top)
    return {
        "file": shown(path),
        "top_cumulative_share": {
            f"{k[0].split('site-packages/')[-1]}:{k[2]}": v[3] / total for k, v in top[:12]
        },
    }
