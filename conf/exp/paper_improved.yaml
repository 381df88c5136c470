# @package _global_
# The paper's experiment with the smallest changes that made it learn reliably (measured:
# docs/results/README.md):
# 1. the actor and critic also observe x, x_hat and the reference (y, y', y''): the correction
#    the plant needs, u1* = u_oracle - u_hat(t, x), depends on x (Delta f(x) = -1.5 x1^3 - ...),
#    which the error e alone does not determine;
# 2. the critic's Adam step alpha_c = 1e-3 (Lillicrap et al.'s value) instead of 5e-3, which
#    made the value estimate, and with it the policy, oscillate;
# 3. the exported policy is the best periodic deterministic evaluation from the training start.
defaults:
  - paper
  - _self_
env:
  features: [e, x, x_hat, ref]
optim:
  critic_lr: 1.0e-3
trainer:
  episodes: 150
  keep: best
tags: [paper, improved]
