# @package _global_
# The paper's experiment (Sec. V, Tables 1-2): mass-spring-damper, x1_ref = sin t - 1,
# ts = 0.1 s, N = 70 (7 s), start [0, 0], reward -e1^2 - e2^2, bound -20 on each step.
defaults:
  - override /plant: mass_spring_damper
  - override /reference: sine
tags: [paper]
