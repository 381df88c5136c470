"""Every benchmark of issue 6 (`python -m benchmarks`): update cost, env step cost, end to end
against SB3, time to result; the goals they are held to, a profile for each goal not met, and
<out>/results.json. Each section is kept in <out>/results.partial.json as it completes, so an
interrupted run resumes (`--resume`) without measuring it again; the file goes once
results.json is written."""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import torch

from benchmarks import ROOT
from benchmarks.e2e import bench_e2e
from benchmarks.envstep import bench_env
from benchmarks.profiles import profile_env, profile_train, profile_update
from benchmarks.record import machine, shown, versions_used, write_result
from benchmarks.update import bench_update, bf16_effect

RESULTS, PARTIAL = "results.json", "results.partial.json"
SECTIONS = ("update_paper", "update_small", "bf16", "env", "train")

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


def time_to_result(runs_dir: Path = ROOT / "docs" / "results" / "paper") -> dict:
    """From the committed runs <runs_dir>/seed_*/metrics.json (not re-run), with what each
    records of the machine and, where it has a versions.json, the commit it ran."""
    runs = {}
    for path in sorted(runs_dir.glob("seed_*/metrics.json")):
        m = json.loads(path.read_text())
        hit = m["episodes_to_threshold"]
        versions = path.parent / "versions.json"
        git = json.loads(versions.read_text()).get("git", {}) if versions.is_file() else {}
        ran_on = m.get("machine", {})
        runs[path.parent.name] = {
            "wall_time_s": m["wall_time_s"],
            "episodes": m["episodes"],
            "episodes_to_threshold": hit,
            # per-episode cost is constant (fixed horizon, one update per sample): linear share
            "wall_to_threshold_s_est": None
            if hit is None
            else m["wall_time_s"] * hit / m["episodes"],
            "non_update_share": 1 - m["time_split_s"]["update"] / m["wall_time_s"],
            "commit": git.get("commit"),
            "cpu": ran_on.get("cpu"),
            "torch": ran_on.get("torch"),
        }
    walls = sorted(r["wall_time_s"] for r in runs.values())
    return {
        "source": f"{shown(runs_dir)}/seed_*/metrics.json",
        "re_run": False,  # the committed runs, read back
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


def _measured_before(out: Path) -> dict:
    """The sections of an interrupted run (the partial file), else of the last complete one."""
    if (out / PARTIAL).is_file():
        return json.loads((out / PARTIAL).read_text())
    if not (out / RESULTS).is_file():
        return {}
    r = json.loads((out / RESULTS).read_text())
    update_paper = dict(r["update_paper"])
    bf16 = update_paper.pop("bf16_effect")
    return {
        "update_paper": update_paper,
        "update_small": r["update_small"],
        "bf16": bf16,
        "env": r["env"],
        "train": r["train"],
    }


def run(
    out: Path, repeats: int = 5, quick: bool = False, compile: bool = True, resume: bool = False
) -> dict:
    """Measure (or, with `resume`, reuse what `out` holds), judge the goals, profile those not
    met and write out/results.json; the results back."""
    torch.set_num_threads(1)
    t0 = time.perf_counter()
    load0 = os.getloadavg()
    calls = 3 if quick else 5
    episodes = 2
    out.mkdir(parents=True, exist_ok=True)
    had_results = resume and (out / RESULTS).is_file()
    previous = json.loads((out / RESULTS).read_text()) if had_results else {}
    done = _measured_before(out) if resume else {}
    reused = set(done) & set(SECTIONS)

    def section(name: str, fn):
        if name not in done:
            done[name] = fn()
            write_result(out, PARTIAL, done)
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
        "profiles": _profiles(out, goals, previous.get("profiles", {})),
        "threads": {
            "torch_intra_op": torch.get_num_threads(),
            "torch_inter_op": torch.get_num_interop_threads(),
            "note": "CPU time per thread is the primary measure (it holds on a shared machine: "
            "see machine.loadavg_before/after)",
        },
        "machine": machine(load0, torch.get_num_threads()),
        "versions": versions_used(),
        "bench_wall_s": time.perf_counter() - t0,
    }
    if reused and previous:  # the figures are (partly) the earlier run's: so are its machine…
        for key in ("machine", "versions", "bench_wall_s"):
            results[key] = previous.get(key, results[key])
        results["resumed"] = (
            f"sections {sorted(reused)} from the earlier run; goals, README table and derived "
            "figures recomputed from them"
        )
    write_result(out, RESULTS, results)
    (out / PARTIAL).unlink(missing_ok=True)
    return results


def _profiles(out: Path, goals: dict, previous: dict) -> dict:
    """A profile for each goal not met (reusing `previous`'s where there is one)."""
    profiles = dict(previous)
    unmet = {k for k, g in goals.items() if not g["met"]}
    wanted = {
        "update_paper": (
            {"update_paper_speedup_vs_plain", "update_paper_over_matmul"},
            lambda: profile_update(512, out / "profile_update_512.txt"),
        ),
        "update_small": (
            {"update_small_ratio_vs_plain"},
            lambda: profile_update(64, out / "profile_update_64.txt"),
        ),
        "env": (
            {"env_samples_per_s.1", "env_samples_per_s.4096"},
            lambda: profile_env(out / "profile_env.txt"),
        ),
        "train": (
            {"train_speedup_vs_sb3", "non_update_share"},
            lambda: profile_train(out / "profile_train.txt"),
        ),
    }
    for name, (keys, fn) in wanted.items():
        if unmet & keys and not profiles.get(name):
            profiles[name] = fn()
    return profiles
