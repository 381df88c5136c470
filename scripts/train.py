"""Train the SMC + DDPG controller: python scripts/train.py +exp=paper"""

import hydra
from omegaconf import DictConfig

from rlsmc.runtime.cli import run
from rlsmc.training.trainer import train


@hydra.main(config_path="../conf", config_name="train", version_base="1.3")
def main(cfg: DictConfig) -> float:
    return run(train, cfg, objective=lambda m: m["final"]["train_start"]["rms_e"][0])


if __name__ == "__main__":
    main()
