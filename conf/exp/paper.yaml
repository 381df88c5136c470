# @package _global_
# The paper's experiment (Sec. V, Tables 1-2): mass-spring-damper, x1_ref = sin t - 1,
# ts = 0.1 s, N = 70 (7 s), start [0, 0], reward -e1^2 - e2^2, bound -20 on each step,
# alpha_a = 1e-4, alpha_c = 5e-3, gamma = 1, tau = 5e-3, |B1| = 70, OU sigma = 0.1.
# Every value above is the config groups' default; this file only names the experiment and
# the one reading the paper leaves open:
defaults:
  - override /plant: mass_spring_damper
  - override /reference: sine
# gamma = 1 is justified in Sec. V as "an episodic task": the episode's end is terminal
# (bootstrapping past N with gamma = 1 would make the return unbounded).
loss:
  bootstrap_on_truncation: false
tags: [paper]
