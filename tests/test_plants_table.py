"""The plant table writer (rlsmc/reporting/plants_table.py) on hand-made run folders."""

from __future__ import annotations

import json

from rlsmc.reporting.plants_table import main


def _write(path, data):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data))


def test_table_has_nominal_and_learned_mean_and_sample_std(tmp_path, capsys):
    for k, (a, b, wall) in enumerate([(0.1, 0.4, 100.0), (0.2, 0.5, 110.0), (0.3, 0.9, 120.0)]):
        final = {"train_start": {"rms_e": [a, 9.0]}, "generalisation": {"rms_e": [b, 9.0]}}
        _write(
            tmp_path / "duffing" / f"seed_{k}" / "metrics.json",
            {"final": final, "wall_time_s": wall},
        )
    starts = {"train_start": {"rms_e": [0.845, 1.0]}, "generalisation": {"rms_e": [0.867, 1.0]}}
    _write(tmp_path / "duffing" / "nominal" / "metrics.json", {"starts": starts})
    assert main([str(tmp_path)]) == 0
    row = [ln for ln in (tmp_path / "README.md").read_text().splitlines() if "`duffing`" in ln]
    # train start: mean 0.2, sample std 0.1; generalisation: mean 0.6, std sqrt(0.07) = 0.26
    assert row == ["| `duffing` | 3 | 0.845 | 0.2 ± 0.1 | 0.867 | 0.6 ± 0.26 | 110 s |"]
    assert "`duffing`" in capsys.readouterr().out


def test_bad_arguments_exit_2(tmp_path):
    assert main([str(tmp_path / "missing")]) == 2


def test_table_into_a_file_between_markers(tmp_path):
    final = {"train_start": {"rms_e": [0.1, 9.0]}, "generalisation": {"rms_e": [0.2, 9.0]}}
    _write(tmp_path / "runs" / "duffing" / "seed_0" / "metrics.json", {"final": final})
    readme = tmp_path / "README.md"
    readme.write_text("a\n<!-- plants:start -->\nold\n<!-- plants:end -->\nb\n")
    assert main([str(tmp_path / "runs"), "--into", f"{readme}:plants"]) == 0
    lines = readme.read_text().splitlines()
    assert lines[:2] == ["a", "<!-- plants:start -->"] and lines[-2:] == [
        "<!-- plants:end -->",
        "b",
    ]
    assert "old" not in lines
    assert lines[4] == "| `duffing` | 1 | — | 0.1 | — | 0.2 | — |"
    readme.write_text("no markers\n")
    assert main([str(tmp_path / "runs"), "--into", f"{readme}:plants"]) == 2
    assert readme.read_text() == "no markers\n"
