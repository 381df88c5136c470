# A matched external disturbance d(t) = 0.5 + 0.5 sin(3t) on the input.
defaults:
  - none
  - _self_
disturbance: {constant: 0.5, amplitude: 0.5, omega: 3.0}
