"""Benchmarks (scripts/bench.py): update cost, env step cost, end-to-end against SB3, time to
result. Figures go to docs/bench/results.json and the README table; never a timed test."""
