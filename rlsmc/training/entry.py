"""What scripts/train.py runs: train(cfg), then the run's summary on stdout."""

from __future__ import annotations

from omegaconf import DictConfig

from rlsmc.reporting.run_summary import summary_lines
from rlsmc.training.trainer import train


def train_and_summarise(cfg: DictConfig) -> dict:
    """train(cfg); then the run dir, the kept policy, its RMS e1 from the named starts and each
    report suite's aggregates on stdout (rlsmc/reporting/run_summary.py); the metrics."""
    metrics = train(cfg)
    print("\n".join([f"rlsmc: {cfg.paths.output_dir}", *summary_lines(metrics)]), flush=True)
    return metrics
