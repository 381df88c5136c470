# y = offset + amplitude*sin(omega*t + phase); the paper's x1_ref = sin(t) - 1.
name: sine
amplitude: 1.0
omega: 1.0
phase: 0.0
offset: -1.0
