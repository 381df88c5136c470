"""scripts/curves.py on hand-written TensorBoard event files: the tag and its fallback, env steps
and episodes on x, the seeds on one grid, the IQM line by hand, the band, the PNG."""

from __future__ import annotations

import numpy as np
import pytest
from torch.utils.tensorboard import SummaryWriter

from rlsmc.reporting.aggregate import iqm
from rlsmc.reporting.learning_curves import TAGS, group_curves, main, on_grid, write_curves

from .test_report import job


def write_events(run, scalars):
    """scalars: {tag: [(step, value), ...]} into <run>/tb."""
    writer = SummaryWriter(str(run / "tb"))
    for tag, points in scalars.items():
        for step, value in points:
            writer.add_scalar(tag, value, step)
    writer.close()


# Four seeds of one configuration logging only today's tag (the fallback), evaluated at
# different env steps (episodes ended early), every 2 episodes; each episode's return logged.
SEEDS = {
    0: ([(10, 0.5), (20, 0.4), (20, 0.4)], [5, 10, 15, 20]),
    1: ([(8, 0.9), (16, 0.2), (26, 0.1)], [4, 8, 12, 16, 21, 26]),
    2: ([(10, 0.7), (20, 0.3), (30, 0.3)], [5, 10, 15, 20, 25, 30]),
    3: ([(10, 0.1), (20, 0.8), (30, 0.6)], [5, 10, 15, 20, 25, 30]),
}


@pytest.fixture
def runs(tmp_path):
    root = tmp_path / "sweep"
    for seed, (evals, ends) in SEEDS.items():
        run = job(root, f"seed_{seed}", ["+exp=paper", f"seed={seed}"], metrics={}, seed=seed)
        write_events(run, {TAGS[1]: evals, "train/episode_return": [(s, -1.0) for s in ends]})
    # Another configuration that logs the validation aggregate too: that one is drawn.
    for seed in (0, 1):
        run = job(root, f"val_{seed}", ["+exp=paper", "actor=mlp", f"seed={seed}"], seed=seed)
        write_events(
            run,
            {
                TAGS[0]: [(10, 1.0 + seed), (20, 2.0 + seed)],
                TAGS[1]: [(10, 9.0), (20, 9.0)],
                "train/episode_return": [(10, -1.0), (20, -1.0)],
            },
        )
    job(root, "no_tb", ["+exp=paper", "actor=mlp", "seed=5"])  # no tb/: left out
    return root


def test_grid_and_iqm_by_hand(runs):
    groups = group_curves([runs])
    assert list(groups) == ["train: +exp=paper", "train: +exp=paper actor=mlp"]
    smc, mlp = groups.values()
    assert [c.tag for c in smc] == [TAGS[1]] * 4 and [c.tag for c in mlp] == [TAGS[0]] * 2
    grid, scores = on_grid(smc)
    # From the last first evaluation (10) to the first last one (20), every x any seed has;
    # seed 1 holds its 0.9 from step 8 to 16.
    np.testing.assert_array_equal(grid, [10, 16, 20])
    np.testing.assert_allclose(
        scores, [[0.5, 0.5, 0.4], [0.9, 0.2, 0.2], [0.7, 0.7, 0.3], [0.1, 0.1, 0.8]]
    )
    # IQM of 4 values: the mean of the middle 2.
    assert iqm(scores[:, 0]) == pytest.approx((0.5 + 0.7) / 2)
    assert iqm(scores[:, 2]) == pytest.approx((0.3 + 0.4) / 2)
    grid, scores = on_grid(mlp)
    np.testing.assert_allclose(scores, [[1.0, 2.0], [2.0, 3.0]])


def test_episodes_on_x(runs):
    (smc, _) = group_curves([runs], axis="episodes").values()
    # Seed 1's evaluations at steps 8, 16, 26 came after its episodes 2, 4, 6.
    np.testing.assert_array_equal(smc[1].x, [2, 4, 6])
    grid, scores = on_grid(smc)
    np.testing.assert_array_equal(grid, [2, 4])  # seed 0 ran 4 episodes
    np.testing.assert_allclose(scores[:, 1], [0.4, 0.2, 0.3, 0.8])


def test_png_and_cli(runs, tmp_path, capsys):
    out = tmp_path / "curves.png"
    groups = write_curves([runs], out, reps=200, log_y=True)
    assert sum(len(c) for c in groups.values()) == 6
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 10_000
    args = [str(runs), "--x", "episodes", "--stat", "median", "--reps", "100"]
    assert main(args) == 0
    assert capsys.readouterr().out.strip() == str(runs / "curves.png")
    assert (runs / "curves.png").is_file()


def test_no_tag_is_one_line_error(runs, capsys):
    assert main([str(runs), "--tag", "eval/nothing", "--out", str(runs / "x.png")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("rlsmc: error: ") and "eval/nothing" in err and err.count("\n") == 1
    assert not (runs / "x.png").exists()
