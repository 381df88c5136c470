"""scripts/plants_table.py's job: the plant table of `make plants` (docs/plants.md).

Reads <root>/<plant>/seed_<k>/metrics.json (training runs) and <root>/<plant>/nominal/metrics.json
(scripts/evaluate.py controller=nominal, deterministic: one run) and writes <root>/README.md:
per plant, the nominal-only and the learned RMS e1 from each named start, learned as mean ± sample
std (ddof = 1) over the seeds, with the mean wall time per run.
"""

from __future__ import annotations

import json
import statistics
import sys
from pathlib import Path

from rlsmc.reporting.markers import parse_into, write_between_markers
from rlsmc.runtime.io import atomic_open

STARTS = ("train_start", "generalisation")


def _fmt(values: list[float]) -> str:
    if not values:
        return "—"
    mean = statistics.fmean(values)
    if len(values) == 1:
        return f"{mean:.3g}"
    return f"{mean:.3g} ± {statistics.stdev(values):.2g}"


def plant_rows(root: Path) -> list[dict]:
    rows = []
    for folder in sorted(p for p in root.iterdir() if p.is_dir()):
        seeds = sorted(folder.glob("seed_*/metrics.json"))
        nominal = folder / "nominal" / "metrics.json"
        if not seeds and not nominal.is_file():
            continue
        runs = [json.loads(p.read_text()) for p in seeds]
        row = {"plant": folder.name, "seeds": len(runs)}
        nom = json.loads(nominal.read_text())["starts"] if nominal.is_file() else {}
        for start in STARTS:
            row[f"nominal/{start}"] = nom[start]["rms_e"][0] if start in nom else None
            row[f"learned/{start}"] = [r["final"][start]["rms_e"][0] for r in runs]
        row["wall_time_s"] = [r["wall_time_s"] for r in runs if "wall_time_s" in r]
        rows.append(row)
    return rows


def table(rows: list[dict]) -> str:
    head = [
        "| plant | seeds | nominal-only RMS e1 (train start) | learned RMS e1 (train start) "
        "| nominal-only RMS e1 (generalisation) | learned RMS e1 (generalisation) "
        "| wall time per run |",
        "|---|---|---|---|---|---|---|",
    ]
    lines = []
    for r in rows:
        nom = [r[f"nominal/{s}"] for s in STARTS]
        wall = f"{statistics.fmean(r['wall_time_s']):.0f} s" if r["wall_time_s"] else "—"
        lines.append(
            f"| `{r['plant']}` | {r['seeds']} | "
            + " | ".join(
                f"{'—' if n is None else f'{n:.3g}'} | {_fmt(r[f'learned/{s}'])}"
                for n, s in zip(nom, STARTS, strict=True)
            )
            + f" | {wall} |"
        )
    return "\n".join(head + lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    into = None
    if len(args) == 3 and args[1] == "--into":
        args, into = args[:1], args[2]
    if len(args) != 1 or not Path(args[0]).is_dir():
        print("usage: scripts/plants_table.py <results dir> [--into FILE:MARKER]", file=sys.stderr)
        return 2
    root = Path(args[0])
    rows = table(plant_rows(root))
    target = None
    if into is not None:
        try:
            target = parse_into(into)
        except ValueError as err:
            print(f"rlsmc: error: --into {into!r}: {err}", file=sys.stderr)
            return 2
    text = (
        "# Plants: nominal-only vs learned (`make plants`)\n\n"
        "RMS e1 over the episode; learned: mean ± sample std over the seeds "
        "(docs/plants.md).\n\n" + rows
    )
    with atomic_open(root / "README.md") as fh:
        fh.write(text)
    if target is not None:
        write_between_markers(*target, rows.rstrip("\n"))
    sys.stdout.write(text)
    return 0
