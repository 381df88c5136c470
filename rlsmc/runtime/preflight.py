"""The command line composed and checked before Hydra runs it (rlsmc/runtime/cli.py `launch`).

Hydra reports its own mistakes (an unknown key without `+`, an unknown group option, a YAML
syntax error, an unparsable override) as blocks of 7 to 90 lines, and a multirun only finds a
bad swept value once its sweep dir exists. Here the config is composed the way Hydra will
compose it (the same search path, --config-path/--config-dir/--config-name, every job of a
basic sweep) and each such mistake becomes one ConfigError line naming the override or the
file:line:column; then the entry point's own check runs on every composed job config.
"""

from __future__ import annotations

import difflib
import os
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import yaml
from omegaconf import DictConfig, OmegaConf, open_dict
from omegaconf.errors import OmegaConfBaseException

from rlsmc.runtime.errors import ConfigError

BASIC_SWEEPER = "hydra._internal.core_plugins.basic_sweeper.BasicSweeper"
COMPOSE_ERRORS = (OmegaConfBaseException, yaml.YAMLError, OSError)

Check = Callable[[DictConfig], None]  # raises ConfigError


def composed_jobs(
    task: Callable, config_path: str, config_name: str, args: Any
) -> tuple[list[tuple[list[str], DictConfig]], bool]:
    """([(job overrides, composed config)], whether every job is listed): one job for a run,
    every job of a basic sweep for a multirun (another sweeper: its base config only)."""
    from hydra._internal.hydra import Hydra
    from hydra._internal.utils import (
        create_automatic_config_search_path,
        detect_calling_file_or_module_from_task_function,
        detect_task_name,
    )
    from hydra.core.global_hydra import GlobalHydra
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.core.utils import validate_config_path
    from hydra.types import RunMode

    name = args.config_name or config_name
    path = args.config_path or config_path
    validate_config_path(path)
    calling_file, calling_module = detect_calling_file_or_module_from_task_function(task)
    search_path = create_automatic_config_search_path(calling_file, calling_module, path)
    if args.config_dir is not None:
        from hydra.core.config_search_path import SearchPathQuery

        folder = os.path.abspath(args.config_dir)
        if not os.path.isdir(folder):
            raise ConfigError(f"--config-dir={args.config_dir}: no such directory")
        search_path.prepend("command-line", f"file://{folder}", SearchPathQuery("schema"))
    GlobalHydra.instance().clear()
    hydra = Hydra.create_main_hydra2(detect_task_name(calling_file, calling_module), search_path)
    overrides = list(args.overrides)

    def compose(job: list[str], mode: RunMode) -> DictConfig:
        try:
            return hydra.compose_config(name, job, run_mode=mode, with_log_configuration=False)
        except Exception as err:
            if not _is_compose_error(err):
                raise
            again = lambda ovs: hydra.compose_config(name, ovs, run_mode=RunMode.RUN)  # noqa: E731
            raise ConfigError(describe(err, job, again)) from None

    try:
        if not args.multirun:
            cfg = compose(overrides, RunMode.RUN)
            _resolve_output_dir(cfg, "run")
            return [(overrides, cfg)], True
        base = compose(overrides, RunMode.MULTIRUN)
        sweeper = base.hydra.sweeper
        if sweeper.get("_target_") != BASIC_SWEEPER:
            _resolve_output_dir(base, "sweep")
            return [(overrides, base)], False
        lines = [f"{k}={v}" for k, v in (sweeper.get("params") or {}).items()] + overrides
        from hydra._internal.core_plugins.basic_sweeper import BasicSweeper

        try:
            parser = OverridesParser.create(config_loader=hydra.config_loader)
            parsed = parser.parse_overrides(lines)
            (jobs,) = BasicSweeper.split_arguments(parsed, None)
        except Exception as err:
            if not _is_compose_error(err):
                raise
            raise ConfigError(describe(err, lines, None)) from None
        out = [(list(job), compose(list(job), RunMode.RUN)) for job in jobs]
        for _, cfg in out:
            _resolve_output_dir(cfg, "sweep")
        return out, True
    finally:
        GlobalHydra.instance().clear()


def _is_compose_error(err: Exception) -> bool:
    from hydra.errors import HydraException

    return isinstance(err, (HydraException, *COMPOSE_ERRORS))


def _resolve_output_dir(cfg: DictConfig, mode: str) -> None:
    """Set hydra.runtime.output_dir as Hydra will (so ${hydra:runtime.output_dir} resolves) and
    make the hydra config current; a run dir that cannot be resolved is named here."""
    from hydra.core.hydra_config import HydraConfig

    key = "hydra.run.dir" if mode == "run" else "hydra.sweep.dir"
    with open_dict(cfg):
        cfg.hydra.runtime.output_dir = "<run dir>"
    HydraConfig.instance().set_config(cfg)
    try:
        folder = OmegaConf.select(cfg, key, throw_on_missing=True)
    except OmegaConfBaseException as err:
        raise ConfigError(f"{key}: cannot be read ({_first(err)})") from None
    why = _uncreatable(Path(str(folder)))
    if why:  # else Hydra's mkdir fails later, a traceback (exit 1) from any launcher
        raise ConfigError(f"{key}={folder}: cannot be created ({why})")


def _uncreatable(folder: Path) -> str | None:
    """Why the directory `folder` cannot be made (None: it is one, or its nearest existing
    ancestor is a directory this process may write into). Creates nothing."""
    here = folder.absolute()
    while not here.exists() and here != here.parent:
        here = here.parent
    if not here.is_dir():
        return f"{here} is not a directory"
    if not os.access(here, os.W_OK | os.X_OK):
        return f"{here} is not writable"
    return None


# -- Hydra's errors as one line -------------------------------------------------------------------
def describe(err: Exception, overrides: list[str], compose: Callable | None) -> str:
    """One line for a composition error: the override (key=value) or file:line:column, and why.
    `compose(overrides)` composes another config (for the keys next to an unknown one)."""
    from hydra.errors import MissingConfigException, OverrideParseException

    if isinstance(err, yaml.MarkedYAMLError):
        return _yaml(err)
    if isinstance(err, OverrideParseException):
        return f"{err.override}: cannot be parsed ({_first(err.message)})"
    if isinstance(err, MissingConfigException):
        return _missing(err, overrides)
    text = _first(err)
    cause = err.__cause__
    m = re.match(r"Could not override '(.+)'\.", text)
    if m:
        line = _override(overrides, m.group(1)) or m.group(1)
        if isinstance(cause, (AttributeError, KeyError)) and compose is not None:
            return f"{line}: {_unknown(cause, m.group(1), overrides, compose)}"
        return f"{line}: {_first(cause) if cause is not None else text}"
    m = re.match(r"Could not append to config\. An item is already at '(.+)'\.", text)
    if m:
        line = _override(overrides, m.group(1)) or m.group(1)
        return f"{line}: {m.group(1)} already exists (set it without +, or force with ++)"
    m = re.match(r"Could not delete from config\. '(.+)' does not exist\.", text)
    if m:
        return f"{_override(overrides, m.group(1)) or m.group(1)}: no such key to delete"
    m = re.match(r"Ambiguous value for argument '(.+)'", text)
    if m:
        return f"{m.group(1)}: several values sweep only with -m (a list is key=[a,b])"
    m = re.match(r"Sweep parameters '(.+)' requires --multirun", text)
    if m:
        return f"{m.group(1)}: a sweep needs -m"
    m = re.match(r"Error merging override (.+)", text)
    if m:
        return f"{m.group(1)}: {_first(cause) if cause is not None else text}"
    if cause is not None and str(cause):
        text = f"{text} ({_first(cause)})"
    return text


def _yaml(err: yaml.MarkedYAMLError) -> str:
    mark = err.problem_mark or err.context_mark
    where = "a YAML file"
    if mark is not None:
        name = Path(str(mark.name))
        if name.is_absolute() and name.is_relative_to(Path.cwd()):
            name = name.relative_to(Path.cwd())
        where = f"{name}:{mark.line + 1}:{mark.column + 1}"
    reason = err.problem or "invalid YAML"
    if err.context:
        ctx = err.context_mark
        at = f" from line {ctx.line + 1}, column {ctx.column + 1}" if ctx is not mark else ""
        reason += f" ({err.context}{at})"
    return f"{where}: {reason}"


def _missing(err, overrides: list[str]) -> str:
    group, _, option = (err.missing_cfg_file or "").rpartition("/")
    if err.options is None or not group:
        return _first(err)
    line = next((o for o in overrides if override_key(o) == group and _value(o) == option), None)
    inside = re.match(r"In '([^']+)'", str(err))
    if line is None:
        line = f"{group}={option}" + (f" (in {inside.group(1)})" if inside else "")
    close = difflib.get_close_matches(option, err.options, n=1)
    hint = f"did you mean {close[0]!r}? " if close else ""
    return f"{line}: no such {group} option ({hint}available: {', '.join(err.options)})"


def _unknown(cause, key: str, overrides: list[str], compose: Callable) -> str:
    """An override of a key that does not exist: the keys next to it, the closest first."""
    missing = getattr(cause, "full_key", None) or key
    parent, _, leaf = str(missing).rpartition(".")
    others = [o for o in overrides if override_key(o) != key]
    try:
        node = compose(others)
        node = node if not parent else OmegaConf.select(node, parent)
        known = [str(k) for k in node.keys() if not (not parent and k == "hydra")]
    except Exception:
        known = []
    close = difflib.get_close_matches(leaf, known, n=1)
    hint = f"did you mean {close[0]!r}?" if close else f"known: {', '.join(known)}"
    name = "" if missing == key else f" {missing}"
    return f"unknown key{name} in {parent or 'the config'} ({hint})"


def override_key(override: str) -> str:
    """The config key a command-line override sets: `+a.b=1`, `~a.b`, `a@pkg=x` -> `a.b`/`a`."""
    return re.split(r"[=@]", override, maxsplit=1)[0].lstrip("+~")


def _value(override: str) -> str:
    return override.partition("=")[2].strip()


def _override(overrides: list[str], key: str) -> str | None:
    return next((o for o in overrides if override_key(o) == key), None)


def _first(err: Any) -> str:
    text = str(err).strip()
    return text.splitlines()[0].strip() if text else type(err).__name__
