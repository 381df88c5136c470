"""Evaluate a controller: python scripts/evaluate.py +exp=paper controller=<name> [suite=test]"""

import hydra
from omegaconf import DictConfig

from rlsmc.reporting.suite_report import evaluate_with_reports
from rlsmc.runtime.cli import run


@hydra.main(config_path="../conf", config_name="evaluate", version_base="1.3")
def main(cfg: DictConfig) -> float:
    return run(evaluate_with_reports, cfg, objective=lambda m: m["rms_e"][0])


if __name__ == "__main__":
    main()
