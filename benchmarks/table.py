"""The README's benchmark table from results.json: the goals and whether each is met, the
update variants, the env step rates, time to result, and what the figures were measured on
(machine, load, versions and commit as results.json records them)."""

from __future__ import annotations

import os
from pathlib import Path


def _fmt(v: float) -> str:
    return f"{v:,.3g}" if abs(v) < 1e4 else f"{v:.3g}"


def table(results: dict, results_link: str) -> str:
    """Markdown; `results_link`: the path of results.json as the table's file links it."""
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
    for name in dict.fromkeys(n for r in env.values() for n in r):
        cells = [_fmt(env[b][name]["median"]) if name in env[b] else "—" for b in env]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    lines += ["", _time_to_result(results["time_to_result"]), "", _measured_on(results)]
    lines[-1] += f" Full figures: [{results_link}]({results_link})."
    return "\n".join(rows + lines)


def _time_to_result(ttr: dict) -> str:
    ran_on = sorted({(r["cpu"], r["torch"]) for r in ttr["runs"].values() if r.get("torch")})
    where = "".join(f"; torch {torch} on {cpu}" for cpu, torch in ran_on)
    return (
        f"Time to result (`+exp=paper`, from the committed runs {ttr['source']}, not re-run"
        f"{where}): median "
        f"wall to the end {ttr['median_wall_to_end_s'] / 60:.1f} min; "
        f"{ttr['reached_threshold']} of {len(ttr['runs'])} seeds reach RMS e1 ≤ 0.1."
    )


def _measured_on(results: dict) -> str:
    m, v = results["machine"], results.get("versions", {})
    git = v.get("git") or {}
    commit = git.get("commit")
    code = (
        f"code at {commit[:10]}{' with local changes' if git.get('dirty') else ''}; "
        if commit
        else ""
    )
    threads = results["threads"]["torch_intra_op"]
    return (
        f"{m['cpu']}, {m['cores']} cores, 1-minute load average {m['loadavg_before'][0]:.1f} "
        f"before and {m['loadavg_after'][0]:.1f} after (the benchmark itself counts 1); "
        f"torch {m['torch']}, {threads} thread{'s' if threads != 1 else ''}; {code}per-thread "
        "CPU time, variants interleaved per repeat, ratios paired."
    )


def link(results_path: Path, into: Path) -> str:
    """results.json's path relative to the folder of the file the table goes into."""
    return os.path.relpath(results_path.resolve(), into.resolve().parent)
