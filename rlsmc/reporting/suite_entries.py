"""The comparison list's entries (conf/comparison/test_suite.yaml) and their suite reports:
each entry is a configuration, either the glob(s) of its run dirs (its seeds) or a model-based
law with the one run dir it is evaluated into. A run without suite_<suite>.json is evaluated
first (scripts/evaluate.py, as a subprocess, into a temporary dir for a trained policy, whose run
dir then gets suite_<suite>.{json,md} and the figures; into its own dir for a law). The table
over them is rlsmc/reporting/suite_comparison.py's."""

from __future__ import annotations

import glob
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from rlsmc.reporting.runs import IGNORED, _natural
from rlsmc.runtime.errors import ConfigError
from rlsmc.runtime.io import read_yaml
from rlsmc.runtime.preflight import override_key

ROOT = Path(__file__).resolve().parents[2]
# Overrides of a training run that scripts/evaluate.py does not take: the SB3 peer's group
# (conf/train_peer.yaml only) besides those that never change a result.
NOT_EVALUATED = ("peer",)


@dataclass
class Entry:
    """One row of the list: `runs` (globs of run dirs) or a `controller` evaluated into `dir`."""

    name: str
    runs: list[str] = field(default_factory=list)
    controller: str | None = None
    dir: str | None = None
    overrides: list[str] = field(default_factory=list)


def load_entries(path: str | Path) -> tuple[str, list[Entry]]:
    """(suite, entries) of a comparison list; ConfigError naming the file and entry otherwise."""
    node = read_yaml(path)
    if not isinstance(node, dict) or not isinstance(node.get("rows"), list):
        raise ConfigError(f"{path}: needs `suite` and a list `rows`")
    suite = node.get("suite", "test")
    if not isinstance(suite, str) or not suite:
        raise ConfigError(f"{path}: suite={suite!r} must be a suite name")
    entries = []
    for i, row in enumerate(node["rows"]):
        where = f"{path}: rows[{i}]"
        if not isinstance(row, dict) or not isinstance(row.get("name"), str):
            raise ConfigError(f"{where}: needs a `name`")
        unknown = set(row) - {"name", "runs", "controller", "dir", "overrides"}
        if unknown:
            raise ConfigError(f"{where}: unknown key(s) {', '.join(sorted(unknown))}")
        runs = row.get("runs", [])
        runs = [runs] if isinstance(runs, str) else runs
        overrides = row.get("overrides", [])
        if not all(isinstance(x, str) for x in [*runs, *overrides]):
            raise ConfigError(f"{where}: `runs` and `overrides` must be strings")
        has_law = row.get("controller") is not None
        if has_law == bool(runs) or (has_law and not isinstance(row.get("dir"), str)):
            raise ConfigError(f"{where}: needs either `runs` or `controller` with `dir`")
        entries.append(
            Entry(row["name"], list(runs), row.get("controller"), row.get("dir"), list(overrides))
        )
    return suite, entries


def entry_dirs(entry: Entry, root: Path) -> list[Path]:
    """The run dirs of an entry (its globs under `root`, in natural order; a law: its dir)."""
    if entry.controller is not None:
        return [root / entry.dir]
    found: dict[Path, None] = {}
    for pattern in entry.runs:
        matches = [Path(p) for p in glob.glob(str(root / pattern)) if Path(p).is_dir()]
        found |= dict.fromkeys(sorted(matches, key=_natural))
    return list(found)


def run_overrides(run_dir: Path) -> list[str]:
    """The run's overrides that scripts/evaluate.py needs to rebuild its plant, observation and
    actor: .hydra/overrides.yaml without hydra.*, IGNORED and NOT_EVALUATED keys."""
    overrides = read_yaml(run_dir / ".hydra" / "overrides.yaml") or []
    if not isinstance(overrides, list) or not all(isinstance(o, str) for o in overrides):
        raise ConfigError(f"{run_dir / '.hydra' / 'overrides.yaml'}: not a list of overrides")

    def kept(o: str) -> bool:
        k = override_key(o)
        top = k.split(".")[0]
        return k not in IGNORED and top != "hydra" and top not in NOT_EVALUATED

    return [o for o in overrides if kept(o)]


def policy_command(run_dir: Path, suite: str, out_dir: Path) -> list[str]:
    """scripts/evaluate.py on a trained run's policy, with the run's own overrides."""
    return [
        sys.executable,
        str(ROOT / "scripts" / "evaluate.py"),
        *run_overrides(run_dir),
        f"suite={suite}",
        "controller=policy",
        f"policy.run_dir={run_dir.resolve()}",
        f"hydra.run.dir={out_dir}",
    ]


def law_command(entry: Entry, suite: str, out_dir: Path) -> list[str]:
    """scripts/evaluate.py on a model-based law, into its own run dir."""
    return [
        sys.executable,
        str(ROOT / "scripts" / "evaluate.py"),
        *entry.overrides,
        f"suite={suite}",
        f"controller={entry.controller}",
        f"hydra.run.dir={out_dir.resolve()}",
    ]


def _run(cmd: list[str]) -> str | None:
    """Run `cmd` from the repository root; None, or the last line of its error output."""
    done = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    if done.returncode == 0:
        return None
    tail = (done.stderr.strip() or done.stdout.strip() or "?").splitlines()[-1]
    return f"exit {done.returncode}: {tail}"


def suite_outputs(folder: Path, suite: str) -> list[Path]:
    """suite_<suite>.json, .md and figures in `folder`."""
    named = [folder / f"suite_{suite}.json", folder / f"suite_{suite}.md"]
    return [p for p in [*named, *sorted(folder.glob(f"suite_{suite}_*.png"))] if p.is_file()]


def ensure_report(entry: Entry, run_dir: Path, suite: str) -> str | None:
    """Evaluate `run_dir` on `suite` unless it has suite_<suite>.json; None, or why it failed."""
    if (run_dir / f"suite_{suite}.json").is_file():
        return None
    print(f"suite_comparison: evaluating {run_dir} on suite {suite}", file=sys.stderr)
    if entry.controller is not None:
        return _run(law_command(entry, suite, run_dir))
    if not (run_dir / "policy.pt").is_file():
        return "no policy.pt to evaluate"
    with tempfile.TemporaryDirectory(prefix="suite_eval_") as tmp:
        error = _run(policy_command(run_dir, suite, Path(tmp) / "eval"))
        if error is None:
            for p in suite_outputs(Path(tmp) / "eval", suite):
                shutil.copyfile(p, run_dir / p.name)
    return error
