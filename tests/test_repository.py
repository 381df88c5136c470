"""What the repository tracks: no links (a committed `.venv` link once replaced a checkout's
ignored .venv directory on the next checkout), nothing of the git-ignored run or environment
folders, and policy files only in the headline runs' dirs (the brief: committed results carry
metrics, CSVs and figures for every run, policies for headline runs only)."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
# The headline runs, whose policies are committed: the recipe, the paper's experiment and its
# fix, the two unstructured/TD3 rows of the paper table, and the plant library's runs.
HEADLINE = (
    "docs/results/robust/",
    "docs/results/paper/",
    "docs/results/paper_improved/",
    "docs/results/ddpg_mlp/",
    "docs/results/td3_smc/",
    "docs/results/plants/",
)


@pytest.fixture(scope="module")
def tracked() -> list[tuple[str, str]]:
    """(mode, path) of every tracked file (one `git ls-files` for the module)."""
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("not a git checkout")
    out = subprocess.run(
        ["git", "ls-files", "-s"], cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout
    return [(line.split()[0], line.split("\t", 1)[1]) for line in out.splitlines()]


def test_no_tracked_link(tracked):
    links = [path for mode, path in tracked if mode == "120000"]
    assert links == []


def test_no_tracked_environment_or_run_folder(tracked):
    ignored = (".venv", "outputs", "multirun")
    bad = [p for _, p in tracked if p.split("/", 1)[0] in ignored]
    assert bad == []


def test_policies_only_in_headline_runs(tracked):
    policies = [p for _, p in tracked if Path(p).name in ("policy.pt", "policy.onnx")]
    assert policies, "the headline runs' policies are committed"
    assert [p for p in policies if not p.startswith(HEADLINE)] == []
