"""The per-seed results table of a multirun of scripts/train.py (README, docs/results/)."""

from __future__ import annotations

import json
import statistics
from pathlib import Path


def load_runs(sweep_dir: str | Path) -> list[tuple[str, dict]]:
    """(run name, metrics.json) for every finished training run directly under sweep_dir."""
    runs = []
    for path in sorted(Path(sweep_dir).glob("*/metrics.json")):
        metrics = json.loads(path.read_text())
        if "final" in metrics:
            runs.append((path.parent.name, metrics))
    return runs


def _fmt(value: float | None, digits: int = 4) -> str:
    return "–" if value is None else f"{value:.{digits}f}"


def seed_table(sweep_dir: str | Path) -> str:
    """Markdown: per seed the final RMS e1 from both starts, episodes to threshold, the kept
    policy's episode, wall time and CPU; then the median over seeds."""
    runs = load_runs(sweep_dir)
    if not runs:
        raise FileNotFoundError(f"{sweep_dir}: no run with a training metrics.json")
    head = (
        "| run | seed | RMS e1 from [0, 0] | RMS e1 from [2, −1] | episodes to RMS e1 ≤ 0.1 "
        "| policy from episode | wall time [s] | machine |\n|---|---|---|---|---|---|---|---|\n"
    )
    rows, start, gen, ett, wall = [], [], [], [], []
    for name, m in runs:
        a = m["final"]["train_start"]["rms_e"][0]
        b = m["final"]["generalisation"]["rms_e"][0]
        start.append(a)
        gen.append(b)
        wall.append(m["wall_time_s"])
        ett.append(m["episodes_to_threshold"])
        machine = m.get("machine", {})
        rows.append(
            f"| {name} | {m['seed']} | {_fmt(a)} | {_fmt(b)} | {m['episodes_to_threshold'] or '–'} "
            f"| {m.get('policy_episode', m['episodes'])} | {m['wall_time_s']:.0f} "
            f"| {machine.get('cpu', '?')}, {machine.get('torch_threads', '?')} thread(s) |"
        )
    reached = [e for e in ett if e is not None]
    median_ett = statistics.median(reached) if len(reached) == len(ett) else None
    med_start, med_gen = _fmt(statistics.median(start)), _fmt(statistics.median(gen))
    med_ett = median_ett if median_ett is not None else f"{len(reached)}/{len(ett)} reached"
    rows.append(
        f"| **median** | | **{med_start}** | **{med_gen}** | {med_ett} | "
        f"| {statistics.median(wall):.0f} | |"
    )
    return head + "\n".join(rows) + "\n"
