"""What ran a benchmark (machine, versions, the load it ran under) and where its results go."""

from __future__ import annotations

import os
from pathlib import Path

from benchmarks import ROOT
from rlsmc.runtime.io import write_json
from rlsmc.runtime.machine import machine_info
from rlsmc.runtime.provenance import package_version, versions

DEFAULT_OUT = ROOT / "docs" / "bench"


def machine(load_before: tuple[float, float, float], threads: int = 1) -> dict:
    """rlsmc.runtime.machine's record with the 1/5/15-minute load averages before and after."""
    return {
        **machine_info(threads),
        "loadavg_before": list(load_before),
        "loadavg_after": list(os.getloadavg()),
    }


def versions_used() -> dict:
    """rlsmc.runtime.provenance's versions (libraries, git commit) and the bench extra's."""
    extra = {"stable_baselines3": "stable-baselines3", "gymnasium": "gymnasium"}
    return versions() | {key: package_version(name) for key, name in extra.items()}


def shown(path: Path) -> str:
    """`path` relative to the repo root when inside it (how results.json names its files)."""
    path = path.resolve()
    return str(path.relative_to(ROOT)) if path.is_relative_to(ROOT) else str(path)


def write_result(out: Path, name: str, result: dict) -> Path:
    """result as out/<name> (atomically; out created); its path."""
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / name, result)
    return out / name


def machine_line(m: dict, path: Path) -> str:
    """What a benchmark prints after its table: the machine, the load around it, the file."""
    return (
        f"\n{m['cpu']}, {m['cores']} cores, torch {m['torch']}, 1 thread; load average\n"
        f"before/after {m['loadavg_before'][0]:.2f} / {m['loadavg_after'][0]:.2f}; {path}"
    )
