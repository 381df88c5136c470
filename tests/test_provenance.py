"""versions.json: the library versions a run used and the git state of its code, checked against
the imported modules and against a git repository built here."""

from __future__ import annotations

import json
import platform
import shutil
import subprocess

import hydra
import numpy
import omegaconf
import pytest
import tensordict
import torch
import torchrl
from omegaconf import OmegaConf

from rlsmc.runtime.provenance import RESOLVED, VERSIONS, git_state, versions, write_provenance

needs_git = pytest.mark.skipif(shutil.which("git") is None, reason="git not installed")


def _git(repo, *args):
    subprocess.run(
        ["git", "-C", str(repo), "-c", "user.name=t", "-c", "user.email=t@t", *args],
        check=True,
        capture_output=True,
    )


def test_versions_are_those_of_the_imported_modules(tmp_path):
    found = versions(tmp_path)  # not a git repository
    assert found["python"] == platform.python_version()
    assert found["torch"] == torch.__version__
    assert found["torchrl"] == torchrl.__version__
    assert found["tensordict"] == tensordict.__version__
    assert found["hydra"] == hydra.__version__
    assert found["omegaconf"] == omegaconf.__version__
    assert found["numpy"] == numpy.__version__
    assert found["git"] == {"commit": None, "dirty": None}


@needs_git
def test_git_state_names_the_commit_and_a_changed_tracked_file(tmp_path):
    _git(tmp_path, "init", "-q")
    (tmp_path / "a.txt").write_text("one\n")
    _git(tmp_path, "add", "a.txt")
    _git(tmp_path, "commit", "-qm", "first")
    head = subprocess.run(
        ["git", "-C", str(tmp_path), "rev-parse", "HEAD"], capture_output=True, text=True
    ).stdout.strip()
    assert len(head) == 40
    assert git_state(tmp_path) == {"commit": head, "dirty": False}
    (tmp_path / "untracked.txt").write_text("run output\n")  # untracked files do not count
    assert git_state(tmp_path) == {"commit": head, "dirty": False}
    (tmp_path / "a.txt").write_text("two\n")
    assert git_state(tmp_path) == {"commit": head, "dirty": True}


def test_write_provenance_writes_versions_seed_and_the_resolved_config(tmp_path):
    cfg = OmegaConf.create(
        {"seed": 4, "env": {"horizon": 7}, "eval": {"horizon": "${env.horizon}"}}
    )
    write_provenance(tmp_path, cfg, seed=4)
    written = json.loads((tmp_path / VERSIONS).read_text())
    assert written["seed"] == 4 and written["torch"] == torch.__version__
    resolved = OmegaConf.load(tmp_path / RESOLVED)
    assert resolved.eval.horizon == 7  # the interpolation is resolved in the file
    assert not list(tmp_path.glob(".*.tmp"))  # atomic writes leave no temp file behind


def test_an_unresolvable_config_still_gets_versions(tmp_path):
    cfg = OmegaConf.create({"seed": 0, "a": "${missing.key}"})
    write_provenance(tmp_path, cfg, seed=0)
    assert (tmp_path / VERSIONS).is_file() and not (tmp_path / RESOLVED).exists()
