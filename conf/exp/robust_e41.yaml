# @package _global_
# E41, the recipe of the eighteenth and nineteenth sessions (docs/results/exploration.md):
# `+exp=robust` without the average of the actor's weights that E42 added to it (twentieth
# session; trainer.policy_average = 0: the trained weights are evaluated and kept). The same
# training as the recipe's, another kept policy; kept so that its runs (docs/results/robust_e41/,
# seeds 30-34; exploration_runs/e41_s35_37, e41_s38_39) and the experiments built on it compose
# as they ran.
defaults:
  - robust_e42
  - _self_
trainer:
  policy_average: 0.0
