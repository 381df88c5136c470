# @package _global_
# Inverted pendulum with the wrong mass and length in its model, tracking 0.5 sin t.
defaults:
  - plant_base
  - override /plant: inverted_pendulum
  - _self_
reference: {amplitude: 0.5, offset: 0.0}
eval:
  starts: {train_start: "${env.x0}", generalisation: [0.5, -0.5]}
tags: [plants, inverted_pendulum]
