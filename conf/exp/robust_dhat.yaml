# @package _global_
# E34, the recipe from the twelfth to the fifteenth session (docs/results/exploration.md): the
# name E34's confirmation on seeds 5-9, E35, E36 and E37 were trained under, kept so that their
# recorded commands still run. `+exp=robust` before reference draws, the Huber loss, 3,200
# episodes and validation_groups joined it (E36/E37, fifteenth session), pinned here; built on
# robust_e37 since the 128-wide networks joined robust (E38, sixteenth session).
defaults:
  - robust_e37
  - _self_
env:
  reference_draws: null
loss:
  loss_function: l2
trainer:
  episodes: 1600
  selection_suite: validation
  selection_key: [median_rms_e1, p90_rms_e1]
