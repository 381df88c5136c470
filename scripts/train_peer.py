"""Train a Stable-Baselines3 peer on the plant: python scripts/train_peer.py +exp=paper peer=sac"""

import hydra
from omegaconf import DictConfig

from rlsmc.runtime.cli import run
from rlsmc.training.peers import train_peer


@hydra.main(config_path="../conf", config_name="train_peer", version_base="1.3")
def main(cfg: DictConfig) -> float:
    return run(train_peer, cfg, objective=lambda m: m["final"]["train_start"]["rms_e"][0])


if __name__ == "__main__":
    main()
