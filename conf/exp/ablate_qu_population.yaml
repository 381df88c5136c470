# @package _global_
# The q_u ablation (conf/exp/ablate_qu.yaml) as ONE population job: 12 agents, q_u in
# {0, 0.01, 0.1, 1} x seeds 0, 1, 2, trained batched in one process (docs/sweeps.md); agent k
# writes <run dir>/agent_<k>/ exactly as the sweep's job of its q_u and seed, and report.py
# tabulates them the same way:
#   python scripts/train.py +exp=ablate_qu_population [trainer.episodes=20]
#   python scripts/report.py <run dir>
defaults:
  - paper_improved
  - _self_
trainer:
  population: 12
  population_seeds: [0, 1, 2, 0, 1, 2, 0, 1, 2, 0, 1, 2]
  population_values:
    env:
      q_u: [0, 0, 0, 0.01, 0.01, 0.01, 0.1, 0.1, 0.1, 1, 1, 1]
hydra:
  run:
    dir: outputs/ablations/qu_population/${now:%Y-%m-%d_%H-%M-%S}
tags: [paper, improved, ablate_qu, population]
