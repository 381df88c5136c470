"""Train a Stable-Baselines3 peer on the plant: python scripts/train_peer.py +exp=paper peer=sac"""

import hydra
from omegaconf import DictConfig

from rlsmc.config.schema import Entry
from rlsmc.runtime.cli import launch, run
from rlsmc.training.peers import TrainPeerConfig, train_peer

CONFIG_PATH, CONFIG_NAME = "../conf", "train_peer"
ENTRY = Entry(TrainPeerConfig)


@hydra.main(config_path=CONFIG_PATH, config_name=CONFIG_NAME, version_base="1.3")
def main(cfg: DictConfig) -> float:
    objective = lambda m: m["final"]["train_start"]["rms_e"][0]  # noqa: E731
    return run(train_peer, cfg, objective=objective, check=ENTRY.check)


if __name__ == "__main__":
    launch(main, CONFIG_PATH, CONFIG_NAME, ENTRY)
