# @package _global_
# E38, the recipe of the sixteenth and seventeenth sessions (docs/results/exploration.md):
# `+exp=robust` with the gamma = 1 it had before E41's 0.98 joined it (eighteenth session), and
# without E42's average of the actor's weights (built on robust_e41), kept so that its runs
# (docs/results/robust_e38/, the seed sets 20-24, 25-29, 30-34 in exploration_runs/) and the
# experiments built on it compose as they ran.
defaults:
  - robust_e41
  - _self_
loss:
  gamma: 1.0
