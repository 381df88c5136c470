# Forced double-well Duffing oscillator (rlsmc/dynamics/plants/duffing.py):
# x2' = −delta x2 − alpha x1 − beta x1³ + forcing cos(omega t) + gain u.
# The model is linear and unforced: it misses the cubic spring, the forcing and some damping.
name: duffing
truth: {delta: 0.3, alpha: -1.0, beta: 1.0, forcing: 0.5, omega: 1.2, gain: 1.0}
model: {delta: 0.2, alpha: -1.0, beta: 0.0, forcing: 0.0, omega: 1.2, gain: 1.2}
mismatch: 1.0
