# Strict-feedback plant in Remark 1's normal coordinates z = (ξ1, ξ1') (rlsmc/dynamics/plants/strict_feedback.py):
# ξ1' = p sin ξ1 + (1 + q ξ1²) ξ2,  ξ2' = −k ξ1 − c ξ2 + b u.
# The model underestimates the nonlinearity (p, q) and the stiffness, and overestimates the gain b.
name: strict_feedback
truth: {p: 2.0, q: 1.0, k: 3.0, c: 0.5, b: 0.6}
model: {p: 1.0, q: 0.5, k: 1.5, c: 1.0, b: 1.0}
mismatch: 1.0
