# Time-varying and state-dependent Δf and Δg on top of the plant's own mismatch.
defaults:
  - none
  - _self_
delta_f: {amplitude: 0.5, omega: 2.0}
delta_g: {amplitude: 0.2, omega: 0.5}
