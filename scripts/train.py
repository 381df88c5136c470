"""Train the SMC + DDPG controller: python scripts/train.py +exp=robust"""

import hydra
from omegaconf import DictConfig

from rlsmc.config.schema import Entry, TrainConfig
from rlsmc.runtime.cli import launch, run
from rlsmc.training.entry import train_and_summarise

CONFIG_PATH, CONFIG_NAME = "../conf", "train"
ENTRY = Entry(TrainConfig)


@hydra.main(config_path=CONFIG_PATH, config_name=CONFIG_NAME, version_base="1.3")
def main(cfg: DictConfig) -> float:
    objective = lambda m: m["final"]["train_start"]["rms_e"][0]  # noqa: E731
    return run(train_and_summarise, cfg, objective=objective, check=ENTRY.check)


if __name__ == "__main__":
    launch(main, CONFIG_PATH, CONFIG_NAME, ENTRY)
