# @package _global_
# Ablation: the size of the plant-model mismatch, truth = model + mismatch * (true - model)
# (0: the model is the truth, 1: the paper, 1.5: beyond it), on paper_improved, 3 seeds:
#   python scripts/train.py -m +exp=ablate_mismatch [hydra/launcher=local]
defaults:
  - paper_improved
  - _self_
hydra:
  sweeper:
    params:
      plant.mismatch: 0,0.25,0.5,1,1.5
      seed: 0,1,2
  sweep:
    dir: outputs/ablations/mismatch/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}_mismatch=${plant.mismatch}_seed=${seed}
tags: [paper, improved, ablate_mismatch]
