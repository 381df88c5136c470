# @package _global_
# The name E34's confirmation on seeds 5-9 and E35 (docs/results/exploration.md) were trained
# under, before d_hat joined the recipe: `+exp=robust`, nothing more, kept so that their
# recorded commands still run.
defaults:
  - robust
  - _self_
