"""The summary a training run prints (rlsmc/reporting/run_summary.py), on hand-made metrics."""

from rlsmc.reporting.run_summary import summary_lines


def _agg(cases, median, worst, failures):
    return {
        "cases": cases,
        "median_rms_e1": median,
        "p90_rms_e1": worst,
        "worst_rms_e1": worst,
        "failures": failures,
    }


def test_summary_names_the_kept_policy_starts_and_suite_groups():
    metrics = {
        "policy_kept": "best",
        "policy_episode": 360,
        "final": {
            "train_start": {"rms_e": [0.0123, 0.5]},
            "generalisation": {"rms_e": [0.0456, 0.5]},
            "suites": {
                "test": {
                    "overall": _agg(75, 0.02, 0.3, 1),
                    "grid": _agg(64, 0.015, 0.3, 1),
                    "references": _agg(4, 0.025, 0.04, 0),
                }
            },
        },
    }
    lines = summary_lines(metrics)
    assert lines[0] == "policy kept: best (episode 360)"
    assert lines[1] == "RMS e1 from train_start 0.0123, generalisation 0.0456"
    assert lines[2].startswith("suite test (75 cases): median 0.02, p90 0.3, worst 0.3, failures 1")
    assert lines[3].split() == "grid 64 cases: median 0.015, worst 0.3, failures 1".split()
    assert lines[4].split() == "references 4 cases: median 0.025, worst 0.04, failures 0".split()
    assert len(lines) == 5


def test_summary_without_suites_is_two_lines():
    metrics = {"policy_kept": "last", "policy_episode": 200, "final": {"t": {"rms_e": [1.0]}}}
    assert summary_lines(metrics) == ["policy kept: last (episode 200)", "RMS e1 from t 1"]
