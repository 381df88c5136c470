# Sliding surface sigma = sum a_i e_i (one a_i per state, surface polynomial Hurwitz) and the
# nominal reaching rate mu_hat (paper eq. 5-7). The paper's example: a = [1, 1], mu_hat = 1.
surface: [1.0, 1.0]
mu: 1.0
# Reaching rate of the oracle SMC designed on the true plant (scripts/evaluate.py controller=oracle).
oracle_eta: 1.0
# Model-based baselines on the original plant (scripts/evaluate.py controller=<name>), both
# designed on the simplified model with a bound on the mismatch it cannot know by itself:
# on the paper's plant |p| <= 16.4 and |dp/dt| <= 15 after reaching (derivation, conditions and
# how the bounds were measured: docs/baselines.md).
boundary_layer:        # u = û_eq − gain·sat(σ̂/phi)/(a_n ĝ)
  gain: 15.0           # (G/ĝ)·gain > |p|: 1.25·15 = 18.75 > 16.4
  phi: 0.2             # h·(G/ĝ)·gain/phi = 0.94 < 1: no discrete-time oscillation in the layer
super_twisting:        # u = û_eq − (k1|σ̂|^½ sign σ̂ + v)/(a_n ĝ), v' = k2 sign σ̂, v(0) = 0
  k1: 11.0             # Levant: k1² >= 4C(Γk2 + C)/(Γ²(Γk2 − C)) = 115.2 with C = 15, Γ = 1.25
  k2: 24.0             # Levant: Γ·k2 > C: 30 > 15
