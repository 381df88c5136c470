# TorchRL TD3Loss (Fujimoto et al. 2018) with the same discount, distance and truncation rule as
# ddpg.yaml: twin critics (independently initialised copies of the two-branch critic; the target
# is the smaller of their target values), target policy smoothing, delayed actor updates.
defaults:
  - ddpg
  - _self_

name: td3
num_qvalue_nets: 2     # critic copies (>= 2)
policy_delay: 2        # the actor and all target networks move every policy_delay critic updates
policy_noise: 0.2      # std of the Gaussian noise added to the target actor's u1
noise_clip: 0.5        # that noise is clipped to ±noise_clip
