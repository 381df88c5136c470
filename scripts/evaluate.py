"""Evaluate a controller: python scripts/evaluate.py +exp=paper controller=<name> [suite=test]"""

import hydra
from omegaconf import DictConfig

from rlsmc.config.schema import Entry
from rlsmc.evaluation.run import EvaluateConfig
from rlsmc.reporting.suite_report import evaluate_with_reports
from rlsmc.runtime.cli import launch, run

CONFIG_PATH, CONFIG_NAME = "../conf", "evaluate"
ENTRY = Entry(EvaluateConfig)


@hydra.main(config_path=CONFIG_PATH, config_name=CONFIG_NAME, version_base="1.3")
def main(cfg: DictConfig) -> float:
    return run(evaluate_with_reports, cfg, objective=lambda m: m["rms_e"][0], check=ENTRY.check)


if __name__ == "__main__":
    launch(main, CONFIG_PATH, CONFIG_NAME, ENTRY)
