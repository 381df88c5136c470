# @package _global_
# A tiny end-to-end run for tests: small networks, short episodes, a few episodes.
env:
  horizon: 10
actor:
  hidden: [16, 16]
  linear: 8
critic:
  obs_hidden: [16]
  action_hidden: [16]
  joint_hidden: [16]
buffer:
  batch_size: 8
trainer:
  episodes: 3
  warmup_steps: 8
  eval_every: 2
  checkpoint_every: 2
  progress: false
figures:
  write: false
tags: [smoke]
