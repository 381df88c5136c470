# Adam for actor (alpha_a) and critic (alpha_c), paper Table 1; tau for soft target updates.
actor_lr: 1.0e-4
critic_lr: 5.0e-3
tau: 5.0e-3
weight_decay: 0.0
grad_clip: null        # max grad norm per network, or null
fused: true            # torch.optim.Adam(fused=True): one kernel per step (docs/bench)
lr_decay_to: 1.0       # both rates fall linearly to this fraction by the last episode (1: constant)
lr_decay_from: 0.5     # ... starting once this fraction of trainer.episodes has ended
bf16_autocast: false   # true: the update's matrix multiplies in bfloat16 (docs/bench: effect)
