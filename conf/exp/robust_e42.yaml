# @package _global_
# E42, the recipe of the twentieth to twenty-third sessions (docs/results/exploration.md):
# `+exp=robust` with the paper's quadratic reward (env.error_power = 2: -e1^2 - 0.1 e2^2) that
# E46 replaced by -|e1| - 0.1 |e2| (twenty-fourth session). Kept so that its runs
# (docs/results/robust_e42/, seeds 30-34; exploration_runs/e42_*), the SB3 peers on its footing
# (docs/results/peers_robust_e42/) and the experiments built on it compose as they ran.
defaults:
  - robust
  - _self_
env:
  error_power: 2.0
