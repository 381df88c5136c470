"""The lines a finished training run prints (scripts/train.py): the kept policy, its RMS e1 from
the named starts, and each suite's group aggregates (metrics.json final.suites)."""

from __future__ import annotations


def _g(x: float) -> str:
    return f"{x:.3g}"


def summary_lines(metrics: dict) -> list[str]:
    """Human-readable summary of a run's metrics.json (what the README's quick start shows)."""
    final = metrics["final"]
    kept = metrics.get("policy_kept", "last")
    lines = [f"policy kept: {kept} (episode {metrics.get('policy_episode')})"]
    starts = {k: v for k, v in final.items() if k != "suites"}
    lines.append("RMS e1 from " + ", ".join(f"{k} {_g(v['rms_e'][0])}" for k, v in starts.items()))
    for name, groups in (final.get("suites") or {}).items():
        overall = groups["overall"]
        lines.append(
            f"suite {name} ({overall['cases']} cases): median {_g(overall['median_rms_e1'])},"
            f" p90 {_g(overall['p90_rms_e1'])}, worst {_g(overall['worst_rms_e1'])},"
            f" failures {overall['failures']} (diverged or worse than the nominal law)"
        )
        for group, agg in groups.items():
            if group == "overall":
                continue
            lines.append(
                f"  {group:<12} {agg['cases']:>3} cases: median {_g(agg['median_rms_e1'])},"
                f" worst {_g(agg['worst_rms_e1'])}, failures {agg['failures']}"
            )
    return lines
