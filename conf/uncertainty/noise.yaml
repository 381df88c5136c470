# Measurement noise on x (std 0.01).
defaults:
  - none
  - _self_
noise_std: 0.01
