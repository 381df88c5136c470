# State-dependent Δf (a softening spring) and Δg (gain falling with the velocity).
defaults:
  - none
  - _self_
delta_f: {cubic: [-0.3, 0.0], linear: [0.5, 0.0]}
delta_g: {tanh: [0.0, -0.3]}
