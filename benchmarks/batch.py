"""Parallel env copies in training (issue 14, item 3): training samples/s and updates/s of the
recommended recipe (`+exp=robust`, 64-wide) for B ∈ {1, 8, 32} env copies at its update-to-data
ratio (one update per transition: trainer.updates_per_step = B), the same number of env samples
per copy, run in turn in one process; docs/bench/batch.json.

    python -m benchmarks.batch [--batches 1,8,32] [--steps 280] [--repeats 2] [--out DIR]
"""

from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path

import torch
from omegaconf import open_dict

from benchmarks.agent import paper_config
from benchmarks.record import DEFAULT_OUT, machine, machine_line, versions_used, write_result
from benchmarks.timing import summary
from rlsmc.training.trainer import train

HORIZON = 70  # the recipe's episode length (env.horizon)


def training_rates(batch: int, steps: int, utd: float, exp: str = "robust") -> dict:
    """One short training run with `batch` env copies, `steps` env samples per copy and
    round(utd · batch) updates per env step: its samples/s and updates/s (loop wall and CPU)."""
    updates_per_step = max(1, round(utd * batch))
    cfg = paper_config(
        [
            f"env.batch_size={batch}",
            f"trainer.updates_per_step={updates_per_step}",
            f"trainer.episodes={batch * steps // HORIZON}",
            "trainer.eval_every=0",
            "trainer.checkpoint_every=0",
            "trainer.progress=false",
            "trainer.selection_suite=null",
            "trainer.report_suites=[]",
            "trainer.keep=last",
            "figures.write=false",
        ],
        exp=exp,
    )
    with tempfile.TemporaryDirectory() as out:
        with open_dict(cfg):
            cfg.paths.output_dir = out
            cfg.logger.enabled = False
        m = train(cfg)
    loop = m["loop_time_s"]
    return {
        "env_samples": m["env_steps"],
        "updates": m["updates"],
        "updates_per_step": updates_per_step,
        "samples_per_s_wall": m["env_steps"] / loop["wall"],
        "samples_per_s_cpu": m["env_steps"] / loop["cpu"],
        "updates_per_s_wall": m["updates"] / loop["wall"],
        "updates_per_s_cpu": m["updates"] / loop["cpu"],
        "update_share": m["time_split_s"]["update"] / loop["wall"],
        "env_share": m["time_split_s"]["env"] / loop["wall"],
    }


def bench_batch(batches: list[int], steps: int, repeats: int, utd: float = 1.0) -> dict:
    """Every batch size `repeats` times, interleaved (a load drift hits them alike)."""
    runs: dict[str, list[dict]] = {str(b): [] for b in batches}
    for _ in range(repeats):
        for b in batches:
            runs[str(b)].append(training_rates(b, steps, utd))
    keys = [k for k in runs[str(batches[0])][0] if k.endswith(("_wall", "_cpu", "_share"))]
    return {
        "rates": {
            b: {k: summary([r[k] for r in rs]) for k in keys} | {"updates": rs[0]["updates"]}
            for b, rs in runs.items()
        },
        "measure": (
            "a short `+exp=robust` training run per batch size B (no periodic evaluation, no "
            f"TensorBoard), {steps} env samples per copy, updates_per_step = round({utd}·B); "
            "rates over the training loop (metrics.json loop_time_s), torch 1 thread"
        ),
        "steps_per_copy": steps,
        "utd": utd,
        "repeats": repeats,
    }


def table(results: dict) -> str:
    lines = [
        "| env copies B | samples/s (wall) | updates/s (wall) | samples/s (CPU) | update share |",
        "|---:|---:|---:|---:|---:|",
    ]
    for b, r in results["rates"].items():
        lines.append(
            f"| {b} | {r['samples_per_s_wall']['median']:.0f} "
            f"| {r['updates_per_s_wall']['median']:.0f} "
            f"| {r['samples_per_s_cpu']['median']:.0f} "
            f"| {r['update_share']['median']:.0%} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batches", default="1,8,32")
    parser.add_argument("--steps", type=int, default=4 * HORIZON, help="env samples per copy")
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="folder of batch.json")
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    load_before = os.getloadavg()
    batches = [int(b) for b in args.batches.split(",")]
    results = bench_batch(batches, args.steps, args.repeats)
    results["machine"] = machine(load_before)
    results["versions"] = versions_used()
    path = write_result(args.out, "batch.json", results)
    print(table(results))
    print(machine_line(results["machine"], path))


if __name__ == "__main__":
    main()
