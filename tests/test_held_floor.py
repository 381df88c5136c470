"""The held-correction floor (rlsmc/evaluation/held_floor.py) against facts that hold whatever
the code: a truth equal to the model needs no correction, and every held correction of it gives
x = x̂ exactly; the sample-ahead search is never worse one step ahead than the held cancellation
it starts from."""

from __future__ import annotations

import pytest

from rlsmc.evaluation.held_floor import CORRECTIONS, held_floor_case

from .conftest import compose_config


@pytest.mark.parametrize("correction", CORRECTIONS)
def test_no_mismatch_no_error(correction, tmp_path):
    cfg = compose_config("train", ["+exp=paper", "plant.mismatch=0", "env.horizon=8"], tmp_path)
    assert held_floor_case(cfg, [2.0, -1.0], correction) <= 1e-6


def test_the_search_one_sample_ahead_beats_holding_the_cancellation(tmp_path):
    cfg = compose_config("train", ["+exp=paper", "env.horizon=1"], tmp_path)
    held = held_floor_case(cfg, [2.0, 2.0], "held_cancellation")
    searched = held_floor_case(cfg, [2.0, 2.0], "one_step_deadbeat")
    nominal = held_floor_case(cfg, [2.0, 2.0], "nominal")
    assert searched <= held < nominal
