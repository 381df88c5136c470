"""scripts/report.py on synthetic run dirs: grouping by configuration, mean ± std, median and
IQM with its bootstrap interval over seeds (hand-computed, and a numpy bootstrap of our own),
episodes to threshold, failed runs by name. The tests that check no interval use few bootstrap
replications (--reps) to stay fast."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest
import yaml

from rlsmc.reporting.report import main, mean_std, report
from rlsmc.reporting.runs import configuration


def job(root, name, overrides, script="train", metrics=None, failure=None, seed=None):
    """A Hydra job dir: .hydra/{overrides,hydra,config}.yaml, and metrics.json or failure.json."""
    d = root / name
    (d / ".hydra").mkdir(parents=True)
    (d / ".hydra" / "overrides.yaml").write_text(yaml.safe_dump(overrides))
    (d / ".hydra" / "hydra.yaml").write_text(yaml.safe_dump({"hydra": {"job": {"name": script}}}))
    (d / ".hydra" / "config.yaml").write_text(yaml.safe_dump({"seed": seed or 0}))
    if metrics is not None:
        (d / "metrics.json").write_text(json.dumps(metrics))
    if failure is not None:
        (d / "failure.json").write_text(json.dumps(failure))
    return d


def train_metrics(seed, rms, gen, track, episodes, wall):
    final = {
        "train_start": {"rms_e": [rms, 9.0], "rms_track": track},
        "generalisation": {"rms_e": [gen, 9.0], "rms_track": 2 * track},
    }
    return {
        "final": final,
        "episodes_to_threshold": episodes,
        "wall_time_s": wall,
        "seed": seed,
    }


@pytest.fixture
def sweep(tmp_path):
    root = tmp_path / "sweep"
    # DDPG-SMC over three seeds; the overrides come in different orders and with a
    # result-neutral key, and still form one configuration.
    rows = [
        (0, 0.1, 1.0, 0.3, 50, 10.0),
        (1, 0.2, 2.0, 0.3, None, 20.0),
        (2, 0.4, 6.0, 0.6, 70, 30.0),
    ]
    for seed, rms, gen, track, ep, wall in rows:
        overrides = ["+exp=paper", f"seed={seed}"]
        if seed == 1:
            overrides = [f"seed={seed}", "trainer.progress=False", "+exp=paper"]
        metrics = train_metrics(seed, rms, gen, track, ep, wall)
        job(root / "ddpg", f"{seed}_smc", overrides, metrics=metrics, seed=seed)
    job(
        root / "ddpg",
        "3_mlp",
        ["+exp=paper", "actor=mlp", "seed=0"],
        metrics=train_metrics(0, 0.5, 0.7, 0.8, None, 40.0),
    )
    job(
        root / "ddpg",
        "4_mlp",
        ["+exp=paper", "actor=mlp", "seed=1"],
        failure={"error": "RuntimeError", "message": "boom at episode 3"},
    )
    job(root / "ddpg", "5_mlp", ["+exp=paper", "actor=mlp", "seed=2"])  # killed: no metrics
    evaluate = {
        "rms_e": [0.99, 0.5],
        "rms_track": 1.0,
        "x0": [0.0, 0.0],
        "starts": {
            "train_start": {"rms_e": [0.99, 0.5], "rms_track": 1.0},
            "generalisation": {"rms_e": [1.02, 0.6], "rms_track": 1.2},
        },
    }
    job(
        root / "model_based",
        "0_nominal",
        ["+exp=paper", "controller=nominal"],
        "evaluate",
        evaluate,
    )
    flat = {"rms_e": [0.25, 0.1], "rms_track": 0.5, "x0": [1.0, 0.0]}  # before named starts
    job(root / "model_based", "1_old", ["+exp=paper", "controller=oracle"], "evaluate", flat)
    return root


def read_csv(path):
    with open(path) as fh:
        return list(csv.DictReader(fh))


def test_mean_and_sample_std_by_hand():
    mean, std = mean_std([0.1, 0.2, 0.4])
    assert mean == pytest.approx(0.7 / 3)
    assert std == pytest.approx(math.sqrt(7 / 300))  # Σ(v − mean)² = 7/150, over n − 1 = 2
    assert mean_std([10.0, 20.0, 30.0]) == pytest.approx((20.0, 10.0))
    assert math.isnan(mean_std([3.0])[1])


def test_per_configuration_table(sweep):
    written = report([sweep], reps=50)
    assert set(written) == {"report.md", "report.csv", "runs.csv"}
    assert all(p.parent == sweep for p in written.values())
    rows = {r["configuration"]: r for r in read_csv(written["report.csv"])}
    assert set(rows) == {
        "train: +exp=paper",
        "train: +exp=paper actor=mlp",
        "evaluate: +exp=paper controller=nominal",
        "evaluate: +exp=paper controller=oracle",
    }
    smc = rows["train: +exp=paper"]
    assert smc["runs"] == "3"
    assert float(smc["rms_e1/train_start_mean"]) == pytest.approx(0.7 / 3)
    assert float(smc["rms_e1/train_start_std"]) == pytest.approx(math.sqrt(7 / 300))
    assert float(smc["rms_e1/generalisation_mean"]) == pytest.approx(3.0)
    assert float(smc["rms_e1/generalisation_std"]) == pytest.approx(math.sqrt(7.0))  # 4+1+9 / 2
    assert float(smc["rms_track/train_start_mean"]) == pytest.approx(0.4)
    assert float(smc["rms_track/train_start_std"]) == pytest.approx(math.sqrt(0.03))
    assert float(smc["episodes_to_threshold_mean"]) == pytest.approx(60.0)
    assert smc["episodes_to_threshold_n"] == "2"  # reached by 2 of the 3 runs
    assert float(smc["wall_time_s_mean"]) == pytest.approx(20.0)
    assert float(smc["wall_time_s_std"]) == pytest.approx(10.0)
    mlp = rows["train: +exp=paper actor=mlp"]
    assert mlp["runs"] == "1" and math.isnan(float(mlp["rms_e1/train_start_std"]))
    nominal = rows["evaluate: +exp=paper controller=nominal"]
    assert float(nominal["rms_e1/generalisation_mean"]) == pytest.approx(1.02)
    assert nominal["episodes_to_threshold_n"] == "0" and nominal["wall_time_s_n"] == "0"
    old = rows["evaluate: +exp=paper controller=oracle"]
    assert float(old["rms_e1/x0=[1.0, 0.0]_mean"]) == pytest.approx(0.25)


def test_markdown_and_failed_runs(sweep):
    md = report([sweep], reps=50)["report.md"].read_text()
    assert "| train: +exp=paper | 3 | 0.2333 ± 0.1528 | 3 ± 2.646 |" in md
    assert "| 60 (2/3) | 20 ± 10 |" in md
    assert "| train: +exp=paper actor=mlp | 1 | 0.5 | 0.7 |" in md
    assert "## Failed runs (2)" in md
    assert "- `ddpg/4_mlp`: RuntimeError: boom at episode 3" in md
    assert "- `ddpg/5_mlp`: no metrics.json (unfinished or killed)" in md
    runs = read_csv(sweep / "runs.csv")
    assert [r["run"] for r in runs if r["status"] == "ok"] == [
        "ddpg/0_smc",
        "ddpg/1_smc",
        "ddpg/2_smc",
        "ddpg/3_mlp",
        "model_based/0_nominal",
        "model_based/1_old",
    ]
    failed = {r["run"]: r["status"] for r in runs if r["status"] != "ok"}
    assert failed == {
        "ddpg/4_mlp": "failed: RuntimeError: boom at episode 3",
        "ddpg/5_mlp": "failed: no metrics.json (unfinished or killed)",
    }
    assert [r["seed"] for r in runs[:3]] == ["0", "1", "2"]


def test_several_run_dirs_and_out(sweep, tmp_path, capsys):
    runs = [sweep / "ddpg" / "0_smc", sweep / "ddpg" / "2_smc"]
    assert main([*map(str, runs), "--out", str(tmp_path / "rep"), "--reps", "50"]) == 0
    assert "| train: +exp=paper | 2 |" in capsys.readouterr().out
    rows = read_csv(tmp_path / "rep" / "report.csv")
    assert float(rows[0]["rms_e1/train_start_mean"]) == pytest.approx(0.25)
    assert float(rows[0]["rms_e1/train_start_std"]) == pytest.approx(math.sqrt(0.045))


def test_no_runs_is_one_line_error(tmp_path, capsys):
    assert main([str(tmp_path)]) == 2
    assert (
        capsys.readouterr().err.strip() == f"rlsmc: error: {tmp_path}: no run dirs (.hydra/) found"
    )


def test_chosen_columns_by_hand_and_missing_metric(tmp_path, capsys):
    """--columns: tv_u from the training start over 2 seeds (mean 3, std √2 by hand); a run
    from before that metric existed shows — and counts 0 values."""
    root = tmp_path / "runs"
    for seed, tv in ((0, 2.0), (1, 4.0)):
        m = train_metrics(seed, 0.1, 0.2, 0.3, None, 1.0)
        m["final"]["train_start"] |= {"tv_u": tv, "max_abs_e1": 0.5 * tv}
        job(root / "new", f"seed_{seed}", ["+exp=paper", f"seed={seed}"], metrics=m, seed=seed)
    job(root / "old", "seed_0", ["actor=mlp"], metrics=train_metrics(0, 0.1, 0.2, 0.3, 5, 1.0))
    cols = "rms_e1/train_start,tv_u/train_start,max_abs_e1/train_start,episodes_to_threshold"
    assert main([str(root), "--columns", cols, "--reps", "50"]) == 0
    out = capsys.readouterr().out
    assert "| runs | rms_e1/train_start | tv_u/train_start | max_abs_e1/train_start |" in out
    assert f"| train: +exp=paper | 2 | 0.1 ± 0 | 3 ± {math.sqrt(2):.4g} | 1.5 ± 0.7071 |" in out
    assert "| train: actor=mlp | 1 | 0.1 | — | — | 5 (1/1) |" in out


def test_table_into_file_between_markers(sweep, tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text("# T\n<!-- cmp:start -->\nold table\n<!-- cmp:end -->\ntail\n")
    args = ["--columns", "rms_e1/train_start", "--into", f"{readme}:cmp", "--reps", "50"]
    assert main([str(sweep), *args]) == 0
    text = readme.read_text()
    assert "old table" not in text
    assert text.startswith("# T\n<!-- cmp:start -->\n| configuration | runs | rms_e1/train_start |")
    assert "| train: +exp=paper | 3 | 0.2333 ± 0.1528 |\n" in text
    assert text.endswith("<!-- cmp:end -->\ntail\n")


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--columns", "rms_e1/train_start,bogus/train_start"], "--columns: 'bogus/train_start'"),
        (["--into", "{readme}:nomarker"], "markers <!-- nomarker:start -->"),
        (["--into", "{missing}:cmp"], "must be FILE:MARKER with an existing FILE"),
    ],
)
def test_bad_columns_or_target_is_one_line_error(sweep, tmp_path, capsys, args, message):
    readme = tmp_path / "README.md"
    readme.write_text("no markers\n")
    args = [a.format(readme=readme, missing=tmp_path / "nope.md") for a in args]
    assert main([str(sweep), *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith("rlsmc: error: ") and message in err and err.count("\n") == 1
    assert readme.read_text() == "no markers\n"
    assert not (sweep / "report.md").exists()


def test_configurations_in_the_order_of_the_paths_given(sweep, capsys):
    """model_based before ddpg when asked so; an evaluation has no episodes to threshold."""
    paths = [str(sweep / "model_based"), str(sweep / "ddpg")]
    assert main([*paths, "--out", str(sweep), "--reps", "50"]) == 0
    rows = [ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("| evaluate")]
    table = (sweep / "report.md").read_text().split("## Per configuration (IQM")[0]
    configs = [ln.split(" | ")[0][2:] for ln in table.splitlines() if ln.startswith("| ")][1:]
    assert configs == [
        "evaluate: +exp=paper controller=nominal",
        "evaluate: +exp=paper controller=oracle",
        "train: +exp=paper",
        "train: +exp=paper actor=mlp",
    ]
    assert rows and all("(0/" not in r for r in rows)


def test_a_sweeps_jobs_in_number_order(tmp_path):
    # Lexical order would put job 10 before job 2 and q_u=1 before q_u=0.01.
    root = tmp_path / "qu"
    values = ["0", "0.01", "0.1", "1"]
    for num in range(12):
        q, seed = values[num // 3], num % 3
        metrics = train_metrics(seed, 0.1 * (num + 1), 1.0, 0.3, None, 1.0)
        job(root, f"{num}_q_u={q}_seed={seed}", [f"env.q_u={q}", f"seed={seed}"], metrics=metrics)
    md = report([root], reps=50)["report.md"].read_text()
    names = [line.split(" | ")[0][2:] for line in md.splitlines() if "_seed=" in line]
    assert names == [f"{n}_q_u={values[n // 3]}_seed={n % 3}" for n in range(12)]
    configs = [line.split(" | ")[0][2:] for line in md.splitlines() if line.endswith(" |")]
    assert [c for c in configs if c.startswith("train: env.q_u=")][:4] == [
        f"train: env.q_u={q}" for q in values
    ]


def _numpy_bootstrap(values, reps, seed=0):
    """An IQM percentile interval of our own: numpy's global RNG seeded, each replication
    drawing n runs with replacement (np.random.choice, as rliable's stratified bootstrap does
    for one task), the IQM as the mean of the sorted middle (n − 2⌊n/4⌋ values)."""
    x = np.asarray(values, dtype=float)
    n, cut = len(x), len(x) // 4
    np.random.seed(seed)
    stats = []
    for _ in range(reps):
        resample = x[np.random.choice(n, (n, 1))][:, 0]
        stats.append(np.sort(resample)[cut : n - cut].mean())
    return np.percentile(stats, [2.5, 97.5])


def test_median_and_iqm_with_interval_per_configuration(tmp_path, capsys):
    """Eight seeds with RMS e1 8, 1, 7, 2, 6, 3, 5, 4 (mean 4.5, median 4.5, IQM = mean of
    3, 4, 5, 6 = 4.5) and generalisation 10·seed² (median of 0, 10, 40, …, 490 = (90+160)/2 =
    125; IQM = (40+90+160+250)/4 = 135); the interval is a numpy bootstrap of our own."""
    root = tmp_path / "runs"
    for seed, rms in enumerate([8.0, 1.0, 7.0, 2.0, 6.0, 3.0, 5.0, 4.0]):
        m = train_metrics(seed, rms, 10.0 * seed**2, 0.3, None, 1.0)
        job(root, f"seed_{seed}", ["+exp=paper", f"seed={seed}"], metrics=m, seed=seed)
    readme = tmp_path / "README.md"
    readme.write_text("<!-- t:start -->\n<!-- t:end -->\n")
    cols = "rms_e1/train_start,rms_e1/generalisation"
    args = ["--columns", cols, "--reps", "400", "--into", f"{readme}:t", "--into-stat", "iqm"]
    assert main([str(root), *args]) == 0
    row = read_csv(root / "report.csv")[0]
    assert float(row["rms_e1/train_start_median"]) == pytest.approx(4.5)
    assert float(row["rms_e1/train_start_iqm"]) == pytest.approx(4.5)
    assert float(row["rms_e1/generalisation_median"]) == pytest.approx(125.0)
    assert float(row["rms_e1/generalisation_iqm"]) == pytest.approx(135.0)
    for col, values in (
        ("rms_e1/train_start", [8.0, 1.0, 7.0, 2.0, 6.0, 3.0, 5.0, 4.0]),
        ("rms_e1/generalisation", [10.0 * s**2 for s in range(8)]),
    ):
        low, high = float(row[f"{col}_iqm_low"]), float(row[f"{col}_iqm_high"])
        assert [low, high] == pytest.approx(_numpy_bootstrap(values, 400), rel=1e-12)
        assert low <= float(row[f"{col}_iqm"]) <= high
    md = (root / "report.md").read_text()
    assert "## Per configuration (median over seeds)" in md
    assert "rliable, 400 replications, seed 0" in md
    iqm_cell = f"4.5 [{low_high(row, 'rms_e1/train_start')}]"
    assert f"| train: +exp=paper | 8 | {iqm_cell} |" in md
    assert f"| train: +exp=paper | 8 | {iqm_cell} |" in readme.read_text()
    assert "| train: +exp=paper | 8 | 4.5 | 125 |" in md  # the median table


def low_high(row, col):
    return f"{float(row[col + '_iqm_low']):.4g}, {float(row[col + '_iqm_high']):.4g}"


def test_bootstrap_is_reproducible(sweep):
    first = read_csv(report([sweep], reps=100)["report.csv"])
    np.random.seed(123)  # the caller's global RNG state does not matter, and is kept
    state = np.random.get_state()[1].copy()
    again = read_csv(report([sweep], reps=100)["report.csv"])
    assert first == again
    assert (np.random.get_state()[1] == state).all()


def _suite(grid_median, grid_worst, worse):
    group = {"median_rms_e1": grid_median, "worst_rms_e1": grid_worst, "worse_than_nominal": 0}
    overall = {"median_rms_e1": grid_median, "worst_rms_e1": grid_worst, "diverged": 0}
    return {"test": {"overall": overall | {"worse_than_nominal": worse}, "grid": group}}


def test_held_out_suite_columns_with_iqm_by_hand(tmp_path, capsys):
    root = tmp_path / "recipe"
    grid = [0.05, 0.01, 0.02, 0.04, 0.03]  # IQM of five: the mean of the middle three, 0.03
    for seed, g in enumerate(grid):
        metrics = train_metrics(seed, 0.1, 0.2, 0.3, 10, 5.0)
        metrics["final"]["suites"] = _suite(g, 10 * g, seed % 2)
        job(root, f"seed_{seed}", ["+exp=robust", f"seed={seed}"], metrics=metrics, seed=seed)
    assert main([str(root), "--suite", "test", "--reps", "0"]) == 0
    row = read_csv(root / "report.csv")[0]
    assert float(row["test/grid/median_rms_e1_iqm"]) == pytest.approx(0.03)
    assert float(row["test/grid/median_rms_e1_median"]) == pytest.approx(0.03)
    assert float(row["test/grid/worst_rms_e1_iqm"]) == pytest.approx(0.3)
    assert float(row["test/overall/worse_than_nominal_mean"]) == pytest.approx(2 / 5)
    header = next(csv.reader((root / "runs.csv").open()))
    suite_cols = [c for c in header if c.startswith("test/")]
    assert suite_cols == [  # groups in the runs' order, overall last, then the failures
        "test/grid/median_rms_e1",
        "test/grid/worst_rms_e1",
        "test/overall/median_rms_e1",
        "test/overall/worst_rms_e1",
        "test/overall/worse_than_nominal",
        "test/overall/diverged",
    ]
    assert "rms_e1/train_start" in header  # the default columns stay
    capsys.readouterr()
    assert main([str(root), "--suite", "validation"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "no run reports final.suites.validation" in err
    cols = "test/grid/p90_rms_e1"
    assert main([str(root), "--columns", cols, "--reps", "0"]) == 0  # a nameable column


def test_configuration_label_drops_what_does_not_change_the_result(tmp_path):
    """Seed, resume, progress and hydra.* overrides (with + or ~ prefixes) leave the label; a
    group chosen into a package (`plant@env.plant=...`) is a configuration and stays."""
    overrides = [
        "+exp=robust",
        "seed=3",
        "+trainer.resume=/x",
        "~trainer.progress",
        "hydra.run.dir=/y",
        "plant@env.plant=duffing",
        "env.q_u=0.1",
    ]
    d = job(tmp_path, "j", overrides)
    assert configuration(d) == ("train", "train: +exp=robust env.q_u=0.1 plant@env.plant=duffing")
