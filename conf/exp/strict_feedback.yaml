# @package _global_
# Strict-feedback plant in Remark 1's normal coordinates, tracking 0.5 sin t.
defaults:
  - plant_base
  - override /plant: strict_feedback
  - _self_
reference: {amplitude: 0.5, offset: 0.0}
eval:
  starts: {train_start: "${env.x0}", generalisation: [1.0, -0.5]}
tags: [plants, strict_feedback]
