"""Benchmarks of issue 6: writes docs/bench/results.json, profiles and the README table.

python scripts/bench.py [--repeats 5] [--quick]
"""

from __future__ import annotations

import argparse

from rlsmc.bench.run import run

if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--quick", action="store_true", help="fewer calls (a dry run)")
    parser.add_argument("--no-compile", action="store_true", help="skip env.compile=true")
    parser.add_argument("--resume", action="store_true", help="reuse sections already measured")
    args = parser.parse_args()
    run(args.repeats, args.quick, not args.no_compile, args.resume)
