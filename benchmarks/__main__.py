"""python -m benchmarks: every benchmark of issue 6 (benchmarks/suite.py) into <out>/results.json
and profiles, and the table into the README between its bench markers.

    python -m benchmarks [--repeats 5] [--quick] [--no-compile] [--resume] [--out DIR]
                         [--into FILE:MARKER | --no-readme]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from benchmarks import ROOT
from benchmarks.record import DEFAULT_OUT
from benchmarks.suite import RESULTS, run
from benchmarks.table import link, table
from rlsmc.reporting.markers import parse_into, write_between_markers
from rlsmc.runtime.provenance import package_version


def _error(message: str) -> None:
    print(f"rlsmc: error: {message}", file=sys.stderr)
    sys.exit(2)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        prog="python -m benchmarks", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--quick", action="store_true", help="fewer calls (a dry run)")
    parser.add_argument("--no-compile", action="store_true", help="skip env.compile=true")
    parser.add_argument("--resume", action="store_true", help="reuse sections already measured")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="folder of results.json")
    parser.add_argument(
        "--into",
        default=f"{ROOT / 'README.md'}:bench",
        metavar="FILE:MARKER",
        help="put the table between <!-- MARKER:start --> and <!-- MARKER:end --> in FILE",
    )
    parser.add_argument("--no-readme", action="store_true", help="write no table")
    args = parser.parse_args(argv)
    into = None
    if not args.no_readme:
        try:
            into = parse_into(args.into)
        except ValueError as err:
            _error(f"--into={args.into}: {err}")
    if package_version("stable-baselines3") is None:
        _error(
            "stable-baselines3: not installed (the end-to-end baseline: pip install -e '.[bench]')"
        )
    results = run(args.out, args.repeats, args.quick, not args.no_compile, args.resume)
    if into is not None:
        write_between_markers(*into, table(results, link(args.out / RESULTS, into[0])))


if __name__ == "__main__":
    main()
