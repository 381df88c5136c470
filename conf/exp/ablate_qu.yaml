# @package _global_
# Ablation: the control-effort weight q_u in the reward r = -sum q_i e_i^2 - q_u u1^2, on
# paper_improved, 3 seeds. One command runs the whole grid (docs/sweeps.md):
#   python scripts/train.py -m +exp=ablate_qu [hydra/launcher=local] [trainer.episodes=20]
defaults:
  - paper_improved
  - _self_
hydra:
  sweeper:
    params:
      env.q_u: 0,0.01,0.1,1
      seed: 0,1,2
  sweep:
    dir: outputs/ablations/qu/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}_q_u=${env.q_u}_seed=${seed}
tags: [paper, improved, ablate_qu]
