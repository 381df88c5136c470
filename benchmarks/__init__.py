"""rlsmc's benchmarks, outside the installed package: run from the repo root as
`python -m benchmarks` (every benchmark of issue 6: docs/bench/results.json, profiles and the
README table) or `python -m benchmarks.<name>` (envstep, laws, collector, update). Speed is
measured here, never in a test; tests/test_perf.py checks that what is timed computes the
pipeline's math.

One clock for the micro-benchmarks: per-thread CPU time (benchmarks/timing.py), torch at one
thread; the end-to-end training runs use process CPU time (their TensorBoard writer has its own
thread)."""

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]  # the repo root: conf/, docs/, README.md
