"""Atomic file writes (a temporary file in the same folder, fsync, then rename), and the readers
of the JSON and YAML files found in run dirs, which may come from someone else: data only, and a
file that is not what it should be is a ConfigError naming it (docs/reliability.md: Trust)."""

from __future__ import annotations

import contextlib
import json
import math
import os
import re
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

import yaml

from rlsmc.runtime.errors import ConfigError


@contextlib.contextmanager
def atomic_open(path: str | Path, mode: str = "w") -> Iterator[IO[Any]]:
    """Open a temp file beside `path`; on success it replaces `path`, on error it is removed."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # mkstemp creates 0600; give the file ordinary permissions
    try:
        with os.fdopen(fd, mode) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def finite_json(obj: Any) -> Any:
    """NaN and ±inf become null so the file stays strict JSON."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: finite_json(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [finite_json(v) for v in obj]
    return obj


def write_json(path: str | Path, obj: Any) -> None:
    with atomic_open(path) as fh:
        json.dump(finite_json(obj), fh, indent=2, allow_nan=False)
        fh.write("\n")


def first_line(err: BaseException, limit: int = 160) -> str:
    """An exception as one short line: its message's first line, or its type's name."""
    text = str(err).strip()
    line = text.splitlines()[0].strip() if text else type(err).__name__
    return line if len(line) <= limit else line[: limit - 1] + "…"


def load_refusal(err: BaseException) -> str:
    """Why `torch.load(weights_only=True)` refused a file, in a few words: the global its pickle
    names that is not data (a function it would call, a class it would build), what else its
    restricted unpickler refused, or the error's first line (a truncated or foreign file)."""
    text = str(err)
    named = re.search(r"GLOBAL (\S+?)(?: whose module| was not)", text)
    if named:
        return f"not plain data: it names {named.group(1)}; rlsmc runs no code from a run dir"
    if "Weights only load failed" in text:  # torch's advice around the unpickler's reason
        found = re.search(r"WeightsUnpickler error: (.+)", text)
        paragraphs = [p.strip() for p in text.split("\n\n") if p.strip()]
        kept = [p for p in paragraphs if not p.startswith(("Weights only", "Check the doc"))]
        reason = found.group(1) if found else (kept[0] if kept else "refused")
        return f"not plain data: {first_line(RuntimeError(reason), 100)}"
    if "PytorchStreamReader" in text:  # the zip archive torch.save writes, cut short or damaged
        return f"truncated or damaged archive: {text.split('.')[0].strip()}"
    return f"{type(err).__name__}: {first_line(err, 100)}"


def read_json(path: str | Path) -> Any:
    """JSON (plain data: dicts, lists, strings, numbers); unreadable or malformed: ConfigError."""
    try:
        return json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError, RecursionError) as err:
        raise ConfigError(f"{path}: unreadable JSON ({first_line(err)})") from None


def read_yaml(path: str | Path) -> Any:
    """YAML through yaml.safe_load (no tags that build Python objects: `!!python/...` is an
    error, not a call); unreadable or malformed: ConfigError."""
    try:
        return yaml.safe_load(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError, RecursionError) as err:
        raise ConfigError(f"{path}: unreadable YAML ({first_line(err)})") from None
