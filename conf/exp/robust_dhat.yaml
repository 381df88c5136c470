# @package _global_
# The recipe (+exp=robust) with d_hat, the last sample's time-delay estimate of the lumped
# uncertainty (docs/training.md), in the observation of both networks: the policy sees what the
# plant it meets did, not only its state (docs/results/exploration.md, E34). On the test suite
# its five seeds have a third of the recipe's worst start (IQM 0.065 against 0.21) and half its
# error from [2, -1]; by the recipe rule (the validation IQM of the median first) it is not the
# recipe: 0.0139 against 0.0126, inside each other's bootstrap intervals.
defaults:
  - robust
  - _self_
env:
  features: [e, x, x_hat, ref, t, d_hat]
actor:
  inputs: [e, x, x_hat, ref, d_hat]
tags: [robust, d_hat]
