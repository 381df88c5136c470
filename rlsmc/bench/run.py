"""scripts/bench.py: run every benchmark of issue 6, write docs/bench/results.json, a profile
for each goal not met, and the README table (between the bench markers)."""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import torch

from rlsmc.bench.agent import ROOT
from rlsmc.bench.e2e import bench_e2e
from rlsmc.bench.envstep import bench_env
from rlsmc.bench.profiles import profile_env, profile_train, profile_update
from rlsmc.bench.update import bench_update, bf16_effect
from rlsmc.runtime.io import atomic_open, write_json
from rlsmc.runtime.machine import machine_info

OUT = ROOT / "docs" / "bench"
README = ROOT / "README.md"
START, END = "<!-- bench:start -->", "<!-- bench:end -->"
PARTIAL = Path("/tmp/rlsmc_bench_partial.json")

# goal: (figure key, comparison, threshold)
GOALS = {
    "update_paper_speedup_vs_plain": (">=", 1.4),
    "update_paper_over_matmul": ("<=", 1.3),
    "update_small_ratio_vs_plain": (">=", 0.8),
    "env_samples_per_s.1": (">=", 5e3),
    "env_samples_per_s.4096": (">=", 1e7),
    "train_speedup_vs_sb3": (">=", 1.5),
    "non_update_share": ("<=", 0.15),
}


def _met(value: float, op: str, goal: float) -> bool:
    return value >= goal if op == ">=" else value <= goal


def time_to_result() -> dict:
    """From the committed runs docs/results/paper/seed_*/metrics.json (not re-run)."""
    runs = {}
    for path in sorted((ROOT / "docs" / "results" / "paper").glob("seed_*/metrics.json")):
        m = json.loads(path.read_text())
        hit = m["episodes_to_threshold"]
        runs[path.parent.name] = {
            "wall_time_s": m["wall_time_s"],
            "episodes": m["episodes"],
            "episodes_to_threshold": hit,
            # per-episode cost is constant (fixed horizon, one update per sample): linear share
            "wall_to_threshold_s_est": None
            if hit is None
            else m["wall_time_s"] * hit / m["episodes"],
            "non_update_share": 1 - m["time_split_s"]["update"] / m["wall_time_s"],
        }
    walls = sorted(r["wall_time_s"] for r in runs.values())
    return {
        "source": "docs/results/paper/seed_*/metrics.json (committed runs, code before this "
        "branch; not re-run here)",
        "runs": runs,
        "median_wall_to_end_s": walls[len(walls) // 2] if walls else None,
        "reached_threshold": sum(r["episodes_to_threshold"] is not None for r in runs.values()),
    }


def steady_non_update_share(runs: dict, steps: int, warmup: int) -> float:
    """The non-update share of a long run, from the short runs' medians: their first `warmup`
    samples have no update, so per sample: (env + rest) / (env + rest + update per update)."""
    loop = steps / runs["samples_per_s_wall"]["median"]
    update = (1 - runs["non_update_share"]["median"]) * loop
    rest = loop - update  # env (policy, plant, buffer) and logging
    per_update = update / (steps - warmup + 1)
    return (rest / steps) / (rest / steps + per_update)


def run(repeats: int = 5, quick: bool = False, compile: bool = True, resume: bool = False) -> dict:
    torch.set_num_threads(1)
    t0 = time.perf_counter()
    load0 = os.getloadavg()
    calls = 3 if quick else 5
    episodes = 2
    # Each section is kept in PARTIAL as it completes: a rerun with resume=True skips it.
    done = json.loads(PARTIAL.read_text()) if resume and PARTIAL.exists() else {}

    def section(name: str, fn):
        if name not in done:
            done[name] = fn()
            PARTIAL.write_text(json.dumps(done))
        return done[name]

    upd_paper = section("update_paper", lambda: bench_update(512, repeats, calls))
    upd_small = section("update_small", lambda: bench_update(64, repeats, calls * 8, bf16=False))
    upd_paper["bf16_effect"] = section("bf16", lambda: bf16_effect(20 if quick else 50))
    env = section("env", lambda: bench_env(repeats, compile))
    # env.compile=true is left out here: its tracing (~10 s per new env) would land in the loop.
    e2e = section("train", lambda: bench_e2e(repeats, episodes, {"pipeline": []}))

    env_best = {
        b: max(r[k]["median"] for k in ("compiled_float64", "eager_float64") if k in r)
        for b, r in env["rates"].items()
    }
    steady = steady_non_update_share(e2e["pipeline"], e2e["env_steps_per_run"], 70)
    figures = {
        "update_paper_speedup_vs_plain": upd_paper["speedup_vs_plain"]["pipeline"]["median"],
        "update_paper_over_matmul": upd_paper["over_gemms"]["pipeline"]["median"],
        "update_small_ratio_vs_plain": upd_small["speedup_vs_plain"]["pipeline"]["median"],
        "env_samples_per_s": env_best,
        "train_speedup_vs_sb3": e2e["pipeline"]["speedup_vs_sb3"]["median"],
        "non_update_share": steady,
    }
    goals = {}
    for key, (op, goal) in GOALS.items():
        head, _, sub = key.partition(".")
        value = figures[head][sub] if sub else figures[head]
        goals[key] = {"measured": value, "goal": f"{op} {goal:g}", "met": _met(value, op, goal)}
    previous = json.loads((OUT / "results.json").read_text()) if resume else {}
    profiles = previous.get("profiles", {}) if resume else {}
    unmet = {k for k, g in goals.items() if not g["met"]}
    if unmet & {"update_paper_speedup_vs_plain", "update_paper_over_matmul"}:
        profiles["update_paper"] = profiles.get("update_paper") or profile_update(
            512, OUT / "profile_update_512.txt"
        )
    if "update_small_ratio_vs_plain" in unmet:
        profiles["update_small"] = profiles.get("update_small") or profile_update(
            64, OUT / "profile_update_64.txt"
        )
    if unmet & {"env_samples_per_s.1", "env_samples_per_s.4096"}:
        profiles["env"] = profiles.get("env") or profile_env(OUT / "profile_env.txt")
    if unmet & {"train_speedup_vs_sb3", "non_update_share"}:
        profiles["train"] = profiles.get("train") or profile_train(OUT / "profile_train.txt")
    results = {
        **figures,
        "goals": goals,
        "headline_variants": {
            "update": "configured defaults: fused Adam + foreach soft update, fp32 "
            "(optim.bf16_autocast=false)",
            "env": "float64 (the simulation contract), the faster of eager and env.compile=true",
            "train": "+exp=paper defaults (env.compile=false), short budget; "
            "non_update_share: per sample after the warm-up (steady_non_update_share), "
            "train.pipeline.non_update_share: the short run's own, warm-up included",
        },
        "update_paper": upd_paper,
        "update_small": upd_small,
        "env": env,
        "train": e2e,
        "time_to_result": time_to_result(),
        "profiles": profiles,
        "threads": {
            "torch_intra_op": torch.get_num_threads(),
            "torch_inter_op": torch.get_num_interop_threads(),
            "note": "1 thread everywhere (conf threads: 1); CPU time per thread is the primary "
            "measure (it holds on a shared machine: see machine.loadavg_before/after)",
        },
        "machine": {
            **machine_info(torch.get_num_threads()),
            "loadavg_before": list(load0),
            "loadavg_after": list(os.getloadavg()),
        },
        "versions": _versions(),
        "bench_wall_s": time.perf_counter() - t0,
    }
    if resume and previous:  # the figures are the earlier run's: so are its machine and time
        results["machine"], results["bench_wall_s"] = previous["machine"], previous["bench_wall_s"]
        results["resumed"] = "goals, README table and derived figures recomputed from it"
    write_json(OUT / "results.json", results)
    write_readme(results)
    return results


def _versions() -> dict:
    import gymnasium
    import hydra
    import stable_baselines3
    import tensordict
    import torchrl

    return {
        "torch": torch.__version__,
        "torchrl": torchrl.__version__,
        "tensordict": tensordict.__version__,
        "hydra": hydra.__version__,
        "stable_baselines3": stable_baselines3.__version__,
        "gymnasium": gymnasium.__version__,
    }


def _fmt(v: float) -> str:
    return f"{v:,.3g}" if abs(v) < 1e4 else f"{v:.3g}"


def table(results: dict) -> str:
    g, up, us = results["goals"], results["update_paper"], results["update_small"]
    rows = [
        "| goal | measured (median [min, max]) | target | met |",
        "|---|---|---|---|",
    ]

    def row(name: str, key: str, s: dict | None) -> None:
        spread = f" [{_fmt(s['min'])}, {_fmt(s['max'])}]" if s else ""
        rows.append(
            f"| {name} | {_fmt(g[key]['measured'])}{spread} | {g[key]['goal']} | "
            f"{'yes' if g[key]['met'] else '**no**'} |"
        )

    row(
        "update, paper sizes: speedup vs plain loop",
        "update_paper_speedup_vs_plain",
        up["speedup_vs_plain"]["pipeline"],
    )
    row(
        "update, paper sizes: time / GEMM time",
        "update_paper_over_matmul",
        up["over_gemms"]["pipeline"],
    )
    row(
        "update, 64 wide: speed vs plain loop",
        "update_small_ratio_vs_plain",
        us["speedup_vs_plain"]["pipeline"],
    )
    env = results["env"]["rates"]
    for b in ("1", "4096"):
        kinds = [k for k in ("compiled_float64", "eager_float64") if k in env[b]]
        best = max(kinds, key=lambda k: env[b][k]["median"])
        row(
            f"env plant-samples/s, B = {b} (float64, {best.split('_')[0]})",
            f"env_samples_per_s.{b}",
            env[b][best],
        )
    tr = results["train"]
    row("training samples/s vs SB3 DDPG", "train_speedup_vs_sb3", tr["pipeline"]["speedup_vs_sb3"])
    raw = tr["pipeline"]["non_update_share"]
    row(
        "non-update share of training wall time, per sample after the warm-up (short runs "
        f"with their warm-up: {raw['median']:.2f} [{raw['min']:.2f}, {raw['max']:.2f}])",
        "non_update_share",
        None,
    )
    per = up["per_update"]
    lines = ["", "| update at batch 70, 512 wide | CPU ms (median) | vs plain |", "|---|---:|---:|"]
    for name in ("before", "fused_adam", "pipeline", "pipeline_bf16", "plain", "gemms"):
        if name in per:
            sp = up["speedup_vs_plain"].get(name, {}).get("median")
            lines.append(
                f"| {name} | {per[name]['cpu_ms']['median']:.1f} | "
                f"{'' if sp is None else f'{sp:.2f}×'} |"
            )
    lines.append("")
    lines.append("| env plant-samples/s (CPU time) | B = 1 | B = 64 | B = 4096 |")
    lines.append("|---|---:|---:|---:|")
    for name in env["1"]:
        lines.append(
            f"| {name} | "
            + " | ".join(_fmt(env[b][name]["median"]) for b in ("1", "64", "4096"))
            + " |"
        )
    ttr = results["time_to_result"]
    m = results["machine"]
    lines += [
        "",
        f"Time to result (`+exp=paper`, committed runs, not re-run): median wall to the end "
        f"{ttr['median_wall_to_end_s'] / 60:.1f} min; {ttr['reached_threshold']} of "
        f"{len(ttr['runs'])} seeds reach RMS e1 ≤ 0.1.",
        "",
        f"{m['cpu']}, {m['cores']} cores, 1-minute load average {m['loadavg_before'][0]:.1f} "
        f"before and {m['loadavg_after'][0]:.1f} after (the benchmark itself counts 1); "
        f"torch {m['torch']}, 1 thread; per-thread CPU time, "
        "variants interleaved per repeat, ratios paired. Full figures: "
        "[docs/bench/results.json](docs/bench/results.json).",
    ]
    return "\n".join(rows + lines)


def write_readme(results: dict) -> None:
    text = README.read_text()
    block = f"{START}\n{table(results)}\n{END}"
    if START in text and END in text:
        head, rest = text.split(START, 1)
        text = head + block + rest.split(END, 1)[1]
    else:
        text = text.rstrip("\n") + "\n\n## Benchmarks (scripts/bench.py)\n\n" + block + "\n"
    with atomic_open(README) as fh:
        fh.write(text)
