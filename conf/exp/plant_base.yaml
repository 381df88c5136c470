# @package _global_
# The settings every plant experiment (conf/exp/<plant>.yaml) shares: paper_improved's observation
# and critic step, with 64-wide networks and few episodes so that one run costs a few minutes on
# one core (the 3-seed table of `make plants`).
defaults:
  - paper_improved
  - _self_
actor:
  hidden: [64, 64]
  linear: 16
critic:
  obs_hidden: [64]
  action_hidden: [64]
  joint_hidden: [64, 64]
trainer:
  episodes: 30
  eval_every: 2
  checkpoint_every: 0
  progress: false
figures:
  write: false
tags: [plants]
