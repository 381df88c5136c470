# @package _global_
# Ablation: the paper's termination bound (-20) read on each step's reward or on the running
# return (Sec. V reads it both ways), on paper_improved, 3 seeds:
#   python scripts/train.py -m +exp=ablate_bound [hydra/launcher=local]
defaults:
  - paper_improved
  - _self_
hydra:
  sweeper:
    params:
      env.bound_on: step,return
      seed: 0,1,2
  sweep:
    dir: outputs/ablations/bound/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}_bound_on=${env.bound_on}_seed=${seed}
tags: [paper, improved, ablate_bound]
