"""What scripts/train.py runs: train(cfg), then the run's summary on stdout."""

from __future__ import annotations

from omegaconf import DictConfig

from rlsmc.reporting.run_summary import summary_lines
from rlsmc.training.trainer import train


def train_and_summarise(cfg: DictConfig) -> dict:
    """train(cfg); then the run dir, the kept policy, its RMS e1 from the named starts and each
    report suite's aggregates on stdout (rlsmc/reporting/run_summary.py), for a population
    those of each agent; the metrics."""
    metrics = train(cfg)
    lines = [f"rlsmc: {cfg.paths.output_dir}"]
    for k, m in enumerate(metrics.get("agents", [metrics])):  # a population: each agent
        lines += [f"agent_{k} (seed {m['seed']}):"] * ("agents" in metrics) + summary_lines(m)
    print("\n".join(lines), flush=True)
    return metrics
