"""Shared test setup: one torch thread, and Hydra composition of the project's configs."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import torch
from hydra import compose, initialize_config_dir
from omegaconf import DictConfig, open_dict

ROOT = Path(__file__).resolve().parents[1]
CONF = ROOT / "conf"

torch.set_num_threads(1)


def compose_config(
    name: str = "train", overrides: list[str] | None = None, out: Path | None = None
) -> DictConfig:
    """Compose conf/<name>.yaml with overrides; paths.output_dir points at `out` (or a dummy)."""
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        cfg = compose(name, overrides=list(overrides or []))
    with open_dict(cfg):
        cfg.paths.output_dir = str(out) if out is not None else "/nonexistent-run-dir"
    return cfg


@pytest.fixture
def make_cfg(tmp_path):
    def _make(*overrides: str, name: str = "train") -> DictConfig:
        return compose_config(name, list(overrides), tmp_path / "run")

    return _make


def _record_suite_evaluations(monkeypatch, entry: Callable[[str, dict], Any]) -> list:
    """Every suite evaluation of the test, in order, as entry(suite name, report)."""
    from rlsmc.evaluation.suite_eval import SuiteEvaluator

    calls: list = []
    evaluate = SuiteEvaluator.__call__

    def recording(self, policy, controller, traj=None):
        report = evaluate(self, policy, controller, traj)
        calls.append(entry(self.name, report))
        return report

    monkeypatch.setattr(SuiteEvaluator, "__call__", recording)
    return calls


@pytest.fixture
def suite_calls(monkeypatch) -> list[tuple[str, dict]]:
    """Every suite evaluation of the test, in order: (suite name, overall aggregates)."""
    return _record_suite_evaluations(monkeypatch, lambda n, r: (n, r["aggregates"]["overall"]))


@pytest.fixture
def suite_reports(monkeypatch) -> list[dict]:
    """Every suite evaluation of the test, in order: its whole report."""
    return _record_suite_evaluations(monkeypatch, lambda n, r: r)
