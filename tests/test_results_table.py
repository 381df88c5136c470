"""The per-seed results table from synthetic run dirs (hand-computed medians)."""

from __future__ import annotations

import json

import pytest

from rlsmc.reporting.seed_table import seed_table


def _run(folder, seed, a, b, ett, wall):
    folder.mkdir(parents=True)
    final = {"train_start": {"rms_e": [a, 0.0]}, "generalisation": {"rms_e": [b, 0.0]}}
    metrics = {
        "final": final,
        "seed": seed,
        "episodes_to_threshold": ett,
        "episodes": 10,
        "wall_time_s": wall,
        "machine": {"cpu": "X", "torch_threads": 1},
    }
    (folder / "metrics.json").write_text(json.dumps(metrics))


def test_seed_table_rows_and_medians(tmp_path):
    _run(tmp_path / "seed_0", 0, 0.1, 0.5, 3, 10.0)
    _run(tmp_path / "seed_1", 1, 0.3, 0.2, 7, 30.0)
    _run(tmp_path / "seed_2", 2, 0.2, 0.4, 5, 20.0)
    (tmp_path / "broken").mkdir()  # no metrics.json: not a row
    lines = seed_table(tmp_path).strip().splitlines()
    assert len(lines) == 2 + 3 + 1
    assert lines[2].startswith("| seed_0 | 0 | 0.1000 | 0.5000 | 3 | 10 | 10 |")
    assert lines[-1] == "| **median** | | **0.2000** | **0.4000** | 5 | | 20 | |"


def test_seed_table_counts_runs_that_never_reached(tmp_path):
    _run(tmp_path / "a", 0, 0.1, 0.5, None, 10.0)
    _run(tmp_path / "b", 1, 0.3, 0.2, 7, 30.0)
    assert "1/2 reached" in seed_table(tmp_path).splitlines()[-1]


def test_seed_table_without_runs_is_an_error(tmp_path):
    with pytest.raises(FileNotFoundError):
        seed_table(tmp_path)
