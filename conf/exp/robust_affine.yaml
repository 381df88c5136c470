# @package _global_
# robust with the affine SMC head (conf/actor/smc_affine.yaml): the trunk reads e and x, the
# nominal law u_hat enters u1 through a learned gain; the critic reads e, x, x_hat and the
# reference (not u_hat, whose magnitude reaches ~20 from the box). Built on robust_dhat (E34:
# the design sine only, the l2 loss, selection on `validation`), as E8 ran.
defaults:
  - robust_dhat
  - override /actor: smc_affine
  - _self_
env:
  features: [e, x, x_hat, ref, u_hat]
  q: [1.0, 1.0]  # robust's settings before the eighth session, as E8 ran (exploration.md)
trainer:
  episodes: 800
actor:
  inputs: [e, x, x_hat, ref]  # robust's, before d_hat joined it
  hidden: [64, 64]
  linear: 16
critic:
  inputs: [e, x, x_hat, ref]
tags: [robust, affine]
