# Per-episode randomisation of the paper plant's truth (mass-spring-damper: m and k, ±20 %).
defaults:
  - none
  - _self_
randomise: {m: [0.64, 0.96], k: [4.4, 6.6]}
