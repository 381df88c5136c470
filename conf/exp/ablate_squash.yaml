# @package _global_
# Ablation: the squash of the SMC head's gain, mu = mu_scale * squash(mu_raw) (paper Fig. 1):
# tanh (mu in (-s, s), the sign of g unknown) vs sigmoid (mu in (0, s)), on paper_improved,
# 3 seeds:  python scripts/train.py -m +exp=ablate_squash [hydra/launcher=local]
defaults:
  - paper_improved
  - _self_
hydra:
  sweeper:
    params:
      actor.squash: tanh,sigmoid
      seed: 0,1,2
  sweep:
    dir: outputs/ablations/squash/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}_squash=${actor.squash}_seed=${seed}
tags: [paper, improved, ablate_squash]
