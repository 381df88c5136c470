"""A table written between `<!-- <marker>:start -->` and `<!-- <marker>:end -->` in a file (the
README's tables, `--into FILE:MARKER`)."""

from __future__ import annotations

from pathlib import Path

from rlsmc.runtime.io import atomic_open


def replace_between_markers(text: str, marker: str, table: str) -> str:
    """`text` with the lines between `<!-- <marker>:start -->` and `<!-- <marker>:end -->`
    replaced by `table`; ValueError if the markers are missing or out of order."""
    start, end = f"<!-- {marker}:start -->", f"<!-- {marker}:end -->"
    i, j = text.find(start), text.find(end)
    if i < 0 or j < i:
        raise ValueError(f"markers {start} … {end} not found in order")
    return text[: i + len(start)] + "\n" + table + "\n" + text[j:]


def parse_into(spec: str) -> tuple[Path, str]:
    """FILE:MARKER of an `--into` option: an existing FILE holding the marker pair; ValueError
    naming what is wrong otherwise."""
    file, _, marker = spec.rpartition(":")
    target = Path(file)
    if not file or not marker or not target.is_file():
        raise ValueError("must be FILE:MARKER with an existing FILE")
    replace_between_markers(target.read_text(), marker, "")
    return target, marker


def write_between_markers(target: Path, marker: str, table: str) -> None:
    """Put `table` between the marker pair in `target`, atomically."""
    text = replace_between_markers(target.read_text(), marker, table)
    with atomic_open(target) as fh:
        fh.write(text)
