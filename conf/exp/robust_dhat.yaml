# @package _global_
# The name E34 (docs/results/exploration.md) was trained under before it became the recipe: the
# committed runs of docs/results/robust/ record `+exp=robust_dhat` in their overrides, and this
# keeps them replayable (tests/test_committed_results.py). It is `+exp=robust`, nothing more.
defaults:
  - robust
  - _self_
