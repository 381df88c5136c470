"""The test-suite comparison table (rlsmc/reporting/suite_comparison.py) on hand-made suite
reports: one row per configuration, IQM and median over seeds computed by hand, failures summed,
entries without run dirs skipped with a note, a missing report evaluated (the subprocess
replaced), the README block rewritten idempotently, and the committed README table current."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from rlsmc.reporting import suite_comparison as sc
from rlsmc.reporting import suite_entries as se
from rlsmc.reporting.markers import write_between_markers
from tests.test_aggregate import numpy_bootstrap

ROOT = Path(__file__).resolve().parents[1]
REPS = 200
GROUPS = ("overall", "grid", "paper_start", "plants", "references")


def suite_report(grid_median, grid_worst=1.0, start=0.5, plants=0.2, refs=0.3, overall=None,
                 worse=0, diverged=0):  # fmt: skip
    """A suite_test.json with the aggregates the table reads (None: a diverged aggregate)."""
    meds = {"grid": grid_median, "paper_start": start, "plants": plants, "references": refs}
    meds["overall"] = grid_median if overall is None else overall
    agg = {g: {"cases": 1, "median_rms_e1": meds[g], "worst_rms_e1": meds[g]} for g in GROUPS}
    agg["grid"]["worst_rms_e1"] = grid_worst
    agg["overall"] |= {"worse_than_nominal": worse, "diverged": diverged}
    return {"suite": "test", "aggregates": agg}


def run_dir(root, rel, report=None, overrides=("+exp=paper",), script="train"):
    d = root / rel
    (d / ".hydra").mkdir(parents=True)
    (d / ".hydra" / "overrides.yaml").write_text(yaml.safe_dump(list(overrides)))
    (d / ".hydra" / "hydra.yaml").write_text(yaml.safe_dump({"hydra": {"job": {"name": script}}}))
    if report is not None:
        (d / "suite_test.json").write_text(json.dumps(report))
    return d


@pytest.fixture
def results(tmp_path):
    """Five seeds of `a`, two of `b` (one with a diverged grid worst and failures), a law's
    one run, an entry with no run dir, and its list."""
    for seed, g in zip((3, 0, 4, 1, 2), (0.6, 0.1, 5.0, 0.2, 0.7), strict=True):
        run_dir(tmp_path, f"res/a/seed_{seed}", suite_report(g, grid_worst=10 * g))
    run_dir(tmp_path, "res/b/seed_0", suite_report(0.4, worse=3))
    run_dir(tmp_path, "res/b/seed_1", suite_report(0.8, grid_worst=None, worse=1, diverged=2))
    run_dir(
        tmp_path, "res/law", suite_report(1.0), ["+exp=paper", "controller=nominal"], "evaluate"
    )
    rows = [
        {"name": "missing", "runs": "res/robust/seed_*"},
        {"name": "A", "runs": "res/a/seed_*"},
        {"name": "B | b", "runs": ["res/b/seed_0", "res/b/seed_1"]},
        {"name": "law", "controller": "nominal", "dir": "res/law", "overrides": ["+exp=paper"]},
    ]
    (tmp_path / "list.yaml").write_text(yaml.safe_dump({"suite": "test", "rows": rows}))
    return tmp_path, [0.1, 0.2, 0.7, 0.6, 5.0]  # grid medians of seeds 0-4


def test_rows_iqm_and_median_by_hand(results):
    root, grid = results
    cmp = sc.compare("list.yaml", root, evaluate=False, reps=REPS)
    assert [r.name for r in cmp.rows] == ["A", "B | b", "law"]
    a, b, law = cmp.rows
    assert [r.path.name for r in a.runs] == [f"seed_{i}" for i in range(5)]  # natural order
    s = a.stats["grid_median"]
    # 5 seeds: ⌊5/4⌋ = 1 cut at each end of 0.1, 0.2, 0.6, 0.7, 5.0
    assert s["iqm"] == pytest.approx((0.2 + 0.6 + 0.7) / 3)
    assert s["median"] == pytest.approx(0.6)
    assert s["n"] == 5
    assert (s["iqm_low"], s["iqm_high"]) == pytest.approx(tuple(numpy_bootstrap(grid, REPS)))
    assert a.stats["grid_worst"]["iqm"] == pytest.approx((2 + 6 + 7) / 3)
    assert a.stats["paper_start"]["iqm"] == pytest.approx(0.5)
    assert a.counts == {"worse_than_nominal": 0, "diverged": 0, "failing_seeds": 0}
    # two seeds: nothing cut, IQM = mean; a diverged worst counts as +inf
    assert b.stats["grid_median"]["iqm"] == pytest.approx(0.6)
    assert b.stats["grid_median"]["median"] == pytest.approx(0.6)
    assert math.isinf(b.stats["grid_worst"]["iqm"]) and math.isinf(b.stats["grid_worst"]["median"])
    assert b.counts == {"worse_than_nominal": 4, "diverged": 2, "failing_seeds": 2}
    assert law.stats["overall_median"]["iqm"] == 1.0 and len(law.runs) == 1
    assert law.runs[0].config == "evaluate: +exp=paper controller=nominal"


def test_table_cells(results):
    root, _ = results
    cmp = sc.compare("list.yaml", root, evaluate=False, reps=REPS)
    iqm = sc.table(cmp, "iqm").splitlines()
    med = sc.table(cmp, "median").splitlines()
    header = [c.strip() for c in iqm[0].strip("|").split("|")]
    assert header == ["configuration", *(c.header for c in sc.COLUMNS), sc.FAILURES_HEADER, "seeds"]
    a = [c.strip() for c in iqm[2].strip("|").split("|")]
    assert a[0] == "A" and a[1].startswith("0.5 [") and a[-2:] == ["0 / 0 (0/5)", "5"]
    b = iqm[3]
    assert b.startswith("| B \\| b |") and "| 4 / 2 (2/2) | 2 |" in b and "| ∞ [1, ∞] |" in b
    assert med[2].split("|")[2].strip() == "0.6"
    assert iqm[4].split("|")[2].strip() == "1" and "| 0 / 0 | 1 |" in iqm[4]  # one run: value


def test_missing_dirs_are_skipped_with_a_note(results):
    root, _ = results
    cmp = sc.compare("list.yaml", root, evaluate=False, reps=0)
    assert cmp.skipped == ["missing: no run dir matches res/robust/seed_*"]
    block = sc.readme_block(cmp, 0)
    assert "missing" not in sc.table(cmp)
    assert "- not in the table: missing: no run dir matches res/robust/seed_*" in block
    # a run dir without a report (and nothing evaluated) is left out of its row, by name
    (root / "res/a/seed_4/suite_test.json").unlink()
    cmp = sc.compare("list.yaml", root, evaluate=False, reps=0)
    assert cmp.problems == ["res/a/seed_4: no suite_test.json"]
    assert len(cmp.rows[0].runs) == 4


def test_marker_write_is_idempotent(results, tmp_path):
    root, _ = results
    readme = tmp_path / "README.md"
    readme.write_text(
        "before\n<!-- suite-comparison:start -->\nold\n<!-- suite-comparison:end -->\nafter\n"
    )
    assert sc.main(["--config", "list.yaml", "--root", str(root), "--no-evaluate",
                    "--reps", "20", "--out", str(tmp_path / "out"),
                    "--into", f"{readme}:suite-comparison"]) == 0  # fmt: skip
    once = readme.read_text()
    assert once.startswith("before\n<!-- suite-comparison:start -->\nIQM [95 % CI]")
    assert once.endswith("\n<!-- suite-comparison:end -->\nafter\n") and "old" not in once
    cmp = sc.compare("list.yaml", root, evaluate=False, reps=20)
    write_between_markers(readme, "suite-comparison", sc.readme_block(cmp, 20))
    assert readme.read_text() == once
    out = (tmp_path / "out" / "report.md").read_text()
    assert "## Per run" in out and "res/a/seed_0" in out
    lines = (tmp_path / "out" / "report.csv").read_text().splitlines()
    assert lines[0].startswith("configuration,seeds,grid_median_n,grid_median_iqm")
    assert len(lines) == 4


def test_bad_list_or_target_is_one_line_error(results, tmp_path, capsys):
    root, _ = results
    (root / "bad.yaml").write_text(yaml.safe_dump({"rows": [{"name": "x"}]}))
    assert sc.main(["--config", "bad.yaml", "--root", str(root), "--no-evaluate"]) == 2
    assert "rows[0]: needs either `runs` or `controller` with `dir`" in capsys.readouterr().err
    readme = tmp_path / "plain.md"
    readme.write_text("no markers\n")
    assert sc.main(["--root", str(root), "--into", f"{readme}:suite-comparison"]) == 2
    assert readme.read_text() == "no markers\n"


def test_evaluation_commands(tmp_path):
    d = run_dir(
        tmp_path,
        "peer/seed_3",
        overrides=["+exp=paper_improved", "peer=td3", "seed=3", "trainer.progress=False",
                   "hydra.job.chdir=false", "+peer.kwargs.learning_starts=10", "env.batch_size=8"],
    )  # fmt: skip
    assert se.run_overrides(d) == ["+exp=paper_improved", "env.batch_size=8"]
    cmd = se.policy_command(d, "test", tmp_path / "eval")
    assert cmd[1].endswith("scripts/evaluate.py")
    assert cmd[2:] == ["+exp=paper_improved", "env.batch_size=8", "suite=test",
                       "controller=policy", f"policy.run_dir={d.resolve()}",
                       f"hydra.run.dir={tmp_path / 'eval'}"]  # fmt: skip
    law = se.Entry("n", controller="oracle", dir="x", overrides=["+exp=paper"])
    assert se.law_command(law, "test", tmp_path)[2:] == [
        "+exp=paper", "suite=test", "controller=oracle", f"hydra.run.dir={tmp_path.resolve()}"
    ]  # fmt: skip


def test_a_missing_report_is_evaluated_and_copied_into_the_run(results, monkeypatch):
    root, _ = results
    run = root / "res/a/seed_4"
    (run / "suite_test.json").unlink()
    (run / "policy.pt").write_bytes(b"")
    calls = []

    def fake_run(cmd):  # what scripts/evaluate.py writes into its hydra.run.dir
        calls.append(cmd)
        out = Path(cmd[-1].split("=", 1)[1])
        out.mkdir(parents=True)
        (out / "suite_test.json").write_text(json.dumps(suite_report(0.05)))
        (out / "suite_test.md").write_text("md")
        (out / "suite_test_grid.png").write_bytes(b"png")
        (out / "metrics.json").write_text("{}")  # the run's own metrics are not replaced
        return None

    monkeypatch.setattr(se, "_run", fake_run)
    cmp = sc.compare("list.yaml", root, evaluate=True, reps=0)
    assert len(calls) == 1 and f"policy.run_dir={run.resolve()}" in calls[0]
    assert sorted(p.name for p in run.iterdir()) == [
        ".hydra", "policy.pt", "suite_test.json", "suite_test.md", "suite_test_grid.png"
    ]  # fmt: skip
    assert cmp.rows[0].stats["grid_median"]["n"] == 5
    assert cmp.rows[0].stats["grid_median"]["median"] == pytest.approx(0.2)  # 0.05 replaced 5.0


def test_over_seeds_reaching_a_diverged_seed():
    s = sc.over_seeds([0.1, 0.2, math.inf, 0.3, 0.4], 50)
    assert s["iqm"] == pytest.approx(0.3) and s["median"] == pytest.approx(0.3)
    assert math.isinf(s["iqm_high"]) and np.isfinite(s["iqm_low"])


def test_committed_readme_table_is_current():
    """The README's block is what the tool writes from the committed suite reports."""
    text = (ROOT / "README.md").read_text()
    start, end = "<!-- suite-comparison:start -->\n", "\n<!-- suite-comparison:end -->"
    block = text[text.index(start) + len(start) : text.index(end)]
    cmp = sc.compare(sc.DEFAULT_CONFIG, ROOT, evaluate=False)
    assert block == sc.readme_block(cmp)
