# @package _global_
# Third-order normal-form plant (conf/plant/chain3.yaml), surface (s + 1)², tracking sin t − 1.
defaults:
  - plant_base
  - override /plant: chain3
  - _self_
smc:
  surface: [1.0, 2.0, 1.0]
env:
  q: [1.0, 1.0, 1.0]
  x0: [0.0, 0.0, 0.0]
eval:
  starts: {train_start: "${env.x0}", generalisation: [2.0, -1.0, 0.0]}
tags: [plants, chain3]
