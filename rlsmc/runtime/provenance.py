"""What reproduces a run: versions.json (Python and library versions, the git commit and
whether the working tree differed from it) and config.resolved.yaml, written into the run dir
at start-up beside Hydra's .hydra/ (the composed config and the overrides)."""

from __future__ import annotations

import platform
import subprocess
from importlib import metadata
from pathlib import Path

from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from rlsmc.runtime.io import atomic_open, write_json

VERSIONS = "versions.json"
RESOLVED = "config.resolved.yaml"
# versions.json key -> distribution name
PACKAGES = {
    "torch": "torch",
    "torchrl": "torchrl",
    "tensordict": "tensordict",
    "hydra": "hydra-core",
    "omegaconf": "omegaconf",
    "numpy": "numpy",
}
REPO = Path(__file__).resolve().parents[2]


def package_version(name: str) -> str | None:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


def git_state(repo: Path = REPO) -> dict:
    """{"commit": HEAD's hash, "dirty": tracked files differ from it}; both None outside git."""

    def git(*args: str) -> str | None:
        try:
            proc = subprocess.run(
                ["git", "-C", str(repo), *args], capture_output=True, text=True, timeout=30
            )
        except (OSError, subprocess.SubprocessError):
            return None
        return proc.stdout if proc.returncode == 0 else None

    commit = git("rev-parse", "HEAD")
    if commit is None:
        return {"commit": None, "dirty": None}
    status = git("status", "--porcelain", "--untracked-files=no")
    return {"commit": commit.strip(), "dirty": None if status is None else bool(status.strip())}


def versions(repo: Path = REPO) -> dict:
    import torch  # its own __version__ carries the build (e.g. +cpu), which metadata may not

    found = {"python": platform.python_version()}
    found |= {key: package_version(name) for key, name in PACKAGES.items()}
    found["torch"] = torch.__version__
    return found | {"git": git_state(repo)}


def write_provenance(out: Path, cfg: DictConfig, seed: int | None) -> None:
    """versions.json (with the seed) and, when the config resolves, config.resolved.yaml."""
    write_json(out / VERSIONS, {**versions(), "seed": seed})
    try:
        text = OmegaConf.to_yaml(cfg, resolve=True)
    except OmegaConfBaseException:  # a bad interpolation: validation reports it as one line
        return
    with atomic_open(out / RESOLVED) as fh:
        fh.write(text)


def job_overrides() -> list[str]:
    """The command-line and sweep overrides of the running Hydra job ([] outside Hydra)."""
    from hydra.core.hydra_config import HydraConfig

    return list(HydraConfig.get().overrides.task) if HydraConfig.initialized() else []
