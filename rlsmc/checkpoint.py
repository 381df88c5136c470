"""Atomic checkpoints (temp file + rename) and their loading with clear errors."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch

from rlsmc.errors import ConfigError
from rlsmc.io import atomic_open

FILENAME = "checkpoint.pt"
# What rlsmc.train writes and reads back (see train._checkpoint).
KEYS = (
    "config",
    "loss",
    "opt_actor",
    "opt_critic",
    "buffer",
    "explore",
    "carrier",
    "counters",
    "best",
    "rng",
)


def save_checkpoint(folder: str | Path, state: dict[str, Any]) -> Path:
    path = Path(folder) / FILENAME
    with atomic_open(path, "wb") as fh:
        torch.save(state, fh)
    return path


def load_checkpoint(run_dir: str | Path) -> dict[str, Any]:
    folder = Path(run_dir)
    if not folder.is_dir():
        raise ConfigError(f"trainer.resume={run_dir}: no such run dir")
    path = folder / FILENAME
    if not path.is_file():
        raise ConfigError(f"trainer.resume={run_dir}: no {FILENAME} in that run dir")
    try:
        state = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as err:  # a truncated or foreign file
        raise ConfigError(
            f"trainer.resume={run_dir}: corrupt {FILENAME} ({type(err).__name__})"
        ) from None
    missing = [k for k in KEYS if not isinstance(state, dict) or k not in state]
    if missing:
        raise ConfigError(
            f"trainer.resume={run_dir}: corrupt {FILENAME} (no {missing[0]!r}; not written by"
            " rlsmc's training)"
        )
    return state
