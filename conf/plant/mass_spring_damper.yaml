# Nonlinear mass-spring-damper (paper eq. 23) and its linear simplified model (eq. 24, Table 2).
# x2' = (-c_lin*x2 - c_quad*x2|x2| - k*x1 - b*x1^3 + u) / m
name: mass_spring_damper
truth: {m: 0.8, c_lin: 0.0, c_quad: 2.2, k: 5.5, b: 1.5}
model: {m: 1.0, c_lin: 2.0, c_quad: 0.0, k: 5.0, b: 0.0}
# The truth simulated = model + mismatch * (true - model): 0 = no mismatch, 1 = the paper.
mismatch: 1.0
