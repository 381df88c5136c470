"""The scripts' shared wrapper.

`launch` checks the command line before Hydra runs it (rlsmc/runtime/preflight.py): a mistake
Hydra would report (unknown key or group option, YAML syntax, unparsable override) or one the
entry point's check finds in the composed config (in every job of a sweep) is one line on stderr
and exit code 2, with nothing written; an override of a key the entry point never reads is one
warning line. HYDRA_FULL_ERROR=1 leaves the command line to Hydra's own reports.

Single run: bad input becomes one line on stderr and exit code 2, and the run dir is removed
when it holds only Hydra's own files. Other errors keep Hydra's report (traceback, exit 1).

Multirun: a job that raises writes failure.json (error type, one-line message, traceback) into
its own output dir, logs one line and returns None (a sweeper records the trial as failed;
NaN would break hydra-optuna-sweeper), so the other jobs go on; at the end of the sweep
`SweepFailures` prints one line per failed job and exits 1. A non-finite objective (a diverged
run) is returned as None too.

Every run dir also gets versions.json and config.resolved.yaml (rlsmc/runtime/provenance.py) first.
"""

from __future__ import annotations

import logging
import math
import os
import shutil
import sys
import time
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol

from hydra.experimental.callback import Callback
from omegaconf import DictConfig, OmegaConf

from rlsmc.runtime.errors import ConfigError
from rlsmc.runtime.provenance import RESOLVED, VERSIONS, write_provenance

HYDRA_ONLY = {".hydra", VERSIONS, RESOLVED}
FAILURE = "failure.json"
log = logging.getLogger("rlsmc")


class Entry(Protocol):
    """An entry point's config rules (rlsmc/config/schema.py Entry)."""

    def check(self, cfg: DictConfig) -> None: ...  # raises ConfigError

    def unread(self, overrides: list[tuple[str, str]]) -> list[str]: ...  # warnings


def launch(task: Callable[[], Any], config_path: str, config_name: str, entry: Entry) -> None:
    """Run the @hydra.main function `task` (declared with config_path and config_name) after
    checking its command line as described above."""
    from hydra._internal.utils import get_args_parser

    args = get_args_parser().parse_args()
    skip = args.help or args.hydra_help or args.info or args.shell_completion
    if not skip and os.environ.get("HYDRA_FULL_ERROR") != "1":
        try:
            warnings = _preflight(task, config_path, config_name, args, entry)
        except ConfigError as err:
            print(f"rlsmc: error: {err}", file=sys.stderr)
            sys.exit(2)
        for warning in warnings:
            print(f"rlsmc: warning: {warning}", file=sys.stderr)
    task()


def _preflight(task, config_path: str, config_name: str, args, entry: Entry) -> list[str]:
    from rlsmc.runtime.preflight import composed_jobs

    jobs, every_job = composed_jobs(task, config_path, config_name, args)
    if args.cfg is not None:
        return []
    errors = []
    for _, cfg in jobs:
        try:
            entry.check(cfg)
        except ConfigError as err:
            errors.append(str(err))
    if errors and len(errors) == len(jobs) and every_job:  # else each failed job is recorded
        raise ConfigError(errors[0] + (" (in every job of the sweep)" if len(jobs) > 1 else ""))
    given = [o.partition("=") for o in args.overrides if "=" in o]
    return entry.unread([(k, v) for k, _, v in given if not k.lstrip("+~").startswith("hydra")])


def run(
    fn: Callable[[DictConfig], Any],
    cfg: DictConfig,
    objective: Callable[[Any], float] = lambda result: result,
    check: Callable[[DictConfig], None] | None = None,
) -> float | None:
    """objective(fn(cfg)), with bad input and failed sweep jobs handled as described above;
    `check(cfg)` (the entry point's config rules) runs before anything is written."""
    out = _multirun_output_dir()
    if out is not None:
        (out / FAILURE).unlink(missing_ok=True)  # a stale record from an earlier sweep
    run_dir = _output_dir()
    try:
        if check is not None:
            check(cfg)
        if run_dir is not None:
            seed = OmegaConf.select(cfg, "seed", default=None, throw_on_resolution_failure=False)
            write_provenance(run_dir, cfg, seed)
        result = fn(cfg)
    except Exception as err:
        if out is not None:
            _record_failure(out, err, cfg, debug=cfg.get("debug") is True)
            return None
        if not isinstance(err, ConfigError) or cfg.get("debug") is True:
            raise
        _remove_unused_run_dir()
        print(f"rlsmc: error: {err}", file=sys.stderr)
        sys.exit(2)
    value = objective(result)
    return float(value) if value is not None and math.isfinite(value) else None


def _output_dir() -> Path | None:
    from hydra.core.hydra_config import HydraConfig

    return Path(HydraConfig.get().runtime.output_dir) if HydraConfig.initialized() else None


def _multirun_output_dir() -> Path | None:
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    if not HydraConfig.initialized() or HydraConfig.get().mode != RunMode.MULTIRUN:
        return None
    return Path(HydraConfig.get().runtime.output_dir)


def _record_failure(out: Path, err: Exception, cfg: DictConfig, debug: bool) -> None:
    from hydra.core.hydra_config import HydraConfig

    from rlsmc.runtime.io import write_json

    message = " ".join(str(err).split()) or type(err).__name__
    job = HydraConfig.get().job
    write_json(
        out / FAILURE,
        {
            "error": type(err).__name__,
            "message": message,
            "config_error": isinstance(err, ConfigError),
            "overrides": list(HydraConfig.get().overrides.task),
            "job_num": job.num,
            "seed": OmegaConf.select(cfg, "seed", default=None, throw_on_resolution_failure=False),
            "traceback": "".join(traceback.format_exception(err)),
        },
    )
    log.error("job %s failed: %s (recorded in %s)", job.num, message, out / FAILURE)
    if debug:
        traceback.print_exception(err)


def _remove_unused_run_dir() -> None:
    """A single run that failed validation leaves no run dir behind (only Hydra's own files)."""
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    if not HydraConfig.initialized() or HydraConfig.get().mode != RunMode.RUN:
        return
    out = Path(HydraConfig.get().runtime.output_dir)
    if out.is_dir() and all(p.name in HYDRA_ONLY or p.suffix == ".log" for p in out.iterdir()):
        shutil.rmtree(out, ignore_errors=True)


class SweepFailures(Callback):
    """Hydra callback (conf/train.yaml: hydra.callbacks): a sweep with a failed job exits 1."""

    def __init__(self) -> None:
        self.started, self.sweep = 0.0, Path()

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        self.started, self.sweep = time.time(), Path(config.hydra.sweep.dir)

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        import json

        failed = sorted(
            p for p in self.sweep.glob(f"**/{FAILURE}") if p.stat().st_mtime >= self.started - 1
        )
        for path in failed:
            message = json.loads(path.read_text()).get("message", "")
            print(f"rlsmc: error: sweep job {path.parent} failed: {message}", file=sys.stderr)
        if failed:
            sys.exit(1)
