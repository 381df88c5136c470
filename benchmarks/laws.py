"""Benchmark (not a test): the cost of the control-law interface on the nominal path.

Baseline in the same process: `Inline`, the coupled plants with the nominal law written inline
in `controls` (the code before rlsmc/control/laws.py: u = û(t, x) + u1, no law call) and a plain
`step`. Measured, for B in {1, 64}: plant-samples per CPU-second of CoupledPlants.step with
law=nominal against Inline (interleaved A/B repeats, medians and the ratio), and of `advance`
under each model-based law for reference. On the micro-benchmarks' clock (benchmarks/timing.py:
per-thread CPU time) rather than wall time: the machine is shared. Writes <out>/laws.json and
prints a markdown table.

    python -m benchmarks.laws [--repeats 7] [--out DIR]
"""

from __future__ import annotations

import argparse
import os
import statistics
from pathlib import Path

import torch
from hydra import compose, initialize_config_dir

from benchmarks import ROOT
from benchmarks.record import DEFAULT_OUT, machine, write_result
from benchmarks.timing import CLOCK
from rlsmc.control import LAWS
from rlsmc.sim.coupled import ORIGINAL, SIMPLIFIED, Controls, CoupledPlants
from rlsmc.sim.physics import make_loop, make_physics

TARGET_S = 0.3  # CPU time of one timed run


class Inline(CoupledPlants):
    """The nominal path without the law interface (the pre-interface code)."""

    def controls(self, t, X, u1, z=None) -> Controls:
        u_both = self.smc.control(t.unsqueeze(-1), X)
        u_hat, u_hat_model = u_both[..., ORIGINAL], u_both[..., SIMPLIFIED]
        return Controls(u_hat=u_hat, u1=u1, u=u_hat + u1, u_hat_model=u_hat_model)

    def step(self, t, X, u1):
        for j in range(self.substeps):
            tj = t + j * self.h
            c = self.controls(tj, X, u1)
            U = torch.stack([c.u, c.u_hat_model], dim=-1)

            def rhs(tau, Z, U=U):
                return self._plants.dynamics(tau.unsqueeze(-1), Z, U)

            X = self._step(rhs, tj, X, self.h)
        return t + self.ts, X


def loops() -> dict[str, CoupledPlants]:
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        cfg = compose("evaluate", overrides=["+exp=paper"])
    physics = make_physics(cfg)
    out = {law: make_loop(cfg, physics, law=law) for law in LAWS}
    n = out["nominal"]
    out["inline"] = Inline(n.true, n.model, n.smc, n.ts, n.substeps, n.integrator)
    return out


def runner(loop: CoupledPlants, batch: int):
    g = torch.Generator().manual_seed(0)
    X0 = torch.rand(batch, 2, 2, generator=g, dtype=torch.float64) - 0.5
    u1 = torch.zeros(batch, dtype=torch.float64)

    def run(steps: int) -> None:
        t, X, z = torch.zeros(batch, dtype=torch.float64), X0, loop.initial_law_state(batch)
        for _ in range(steps):
            if z is None:
                t, X = loop.step(t, X, u1)
            else:
                t, X, z = loop.advance(t, X, u1, z)

    return run


def timed(run, steps: int) -> float:
    start = CLOCK()
    run(steps)
    return CLOCK() - start


def calibrate(run) -> int:
    run(2)
    steps = 4
    while timed(run, steps) < TARGET_S / 4:
        steps *= 4
    return max(1, round(steps * TARGET_S / timed(run, steps)))


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="folder of laws.json")
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    load_before = os.getloadavg()
    results = []
    for batch in (1, 64):
        runs = {name: runner(loop, batch) for name, loop in loops().items()}
        steps = calibrate(runs["inline"])
        rates: dict[str, list[float]] = {name: [] for name in runs}
        for _ in range(args.repeats):  # interleaved, so drifting load hits every case alike
            for name, run in runs.items():
                rates[name].append(batch * steps / timed(run, steps))
        med = {name: statistics.median(r) for name, r in rates.items()}
        for name, r in rates.items():
            results.append(
                {
                    "batch": batch,
                    "case": name,
                    "steps_per_run": steps,
                    "samples_per_cpu_s": {"median": med[name], "min": min(r), "max": max(r)},
                    "ratio_to_inline": med[name] / med["inline"],
                }
            )
    report = {
        "what": "plant-samples per CPU-second (time.thread_time) of CoupledPlants.step/advance "
        "(paper plant, 10 RK4 substeps); 'inline' is the nominal law without the law interface, "
        "same process",
        "machine": machine(load_before),
        "results": results,
    }
    path = write_result(args.out, "laws.json", report)
    print("| B | case | samples/CPU-s (median) | min | max | ratio to inline |")
    print("|---:|---|---:|---:|---:|---:|")
    for r in results:
        s = r["samples_per_cpu_s"]
        print(
            f"| {r['batch']} | {r['case']} | {s['median']:,.0f} | {s['min']:,.0f} "
            f"| {s['max']:,.0f} | {r['ratio_to_inline']:.3f} |"
        )
    m = report["machine"]
    print(f"\n{m['cpu']}, {m['cores']} cores, torch {m['torch']}, 1 thread;")
    print(f"load average before/after: {load_before[0]:.2f} / {m['loadavg_after'][0]:.2f}")
    print(f"written to {path}")


if __name__ == "__main__":
    main()
