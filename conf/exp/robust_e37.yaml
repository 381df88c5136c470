# @package _global_
# E37, the recipe of the fifteenth session (docs/results/exploration.md): `+exp=robust` with the
# 64-wide networks it had before E38's 128-wide ones joined it (sixteenth session; built on
# robust_e38, gamma = 1, since E41's gamma = 0.98 joined robust), kept so that
# its runs (docs/results/robust_e37/, the confirmations on seeds 10-14 and 15-19) and the
# experiments built on it compose as they ran.
defaults:
  - robust_e38
  - _self_
actor:
  hidden: [64, 64]
  linear: 16
critic:
  obs_hidden: [64]
  action_hidden: [64]
  joint_hidden: [64, 64]
