"""The scripts' shared wrapper: bad input becomes one line on stderr and exit code 2."""

from __future__ import annotations

import shutil
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from omegaconf import DictConfig

from rlsmc.errors import ConfigError

HYDRA_ONLY = {".hydra"}


def run(fn: Callable[[DictConfig], Any], cfg: DictConfig) -> Any:
    try:
        return fn(cfg)
    except ConfigError as err:
        if cfg.get("debug", False):
            raise
        _remove_unused_run_dir()
        print(f"rlsmc: error: {err}", file=sys.stderr)
        sys.exit(2)


def _remove_unused_run_dir() -> None:
    """A single run that failed validation leaves no run dir behind (only Hydra's own files)."""
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    if not HydraConfig.initialized() or HydraConfig.get().mode != RunMode.RUN:
        return
    out = Path(HydraConfig.get().runtime.output_dir)
    if out.is_dir() and all(p.name in HYDRA_ONLY or p.suffix == ".log" for p in out.iterdir()):
        shutil.rmtree(out, ignore_errors=True)
