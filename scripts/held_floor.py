"""What a correction held over each sample achieves with the true plant (docs/training.md):
python scripts/held_floor.py +exp=paper  -> <run dir>/held_floor.json and a table."""

import hydra
from omegaconf import DictConfig

from rlsmc.config.schema import Entry, TrainConfig
from rlsmc.evaluation.held_floor import held_floor_report
from rlsmc.runtime.cli import launch, run

CONFIG_PATH, CONFIG_NAME = "../conf", "train"
ENTRY = Entry(TrainConfig)


@hydra.main(config_path=CONFIG_PATH, config_name=CONFIG_NAME, version_base="1.3")
def main(cfg: DictConfig) -> float:
    return run(held_floor_report, cfg, objective=lambda rows: rows[1]["one_step_deadbeat"])


if __name__ == "__main__":
    launch(main, CONFIG_PATH, CONFIG_NAME, ENTRY)
