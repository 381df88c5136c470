# Uncertainty models on the ORIGINAL plant and its measurement (rlsmc/dynamics/uncertainty.py,
# docs/plants.md): x_n' = F + Δf(t, x) + G·(1 + δg(t, x))·(sat(u) + d(t)), x measured with noise.
# This default changes nothing; the other files of this group set one model each, and every key
# is sweepable (e.g. -m uncertainty=disturbance uncertainty.disturbance.constant=0,1,2).
delta_f:               # Δf = amplitude·sin(omega·t) + Σ linear_i·x_i + Σ cubic_i·x_i³
  amplitude: 0.0
  omega: 1.0
  linear: null         # null, or one coefficient per state
  cubic: null
delta_g:               # δg = amplitude·sin(omega·t) + Σ tanh_i·tanh(x_i), |amplitude| + Σ|tanh_i| < 1
  amplitude: 0.0
  omega: 1.0
  tanh: null
disturbance:           # d(t) = constant + amplitude·sin(omega·t), added to the input (matched)
  constant: 0.0
  amplitude: 0.0
  omega: 1.0
noise_std: 0.0         # Gaussian noise on the measured x (the e and x features), seeded
saturation: null       # actuator limit |u| <= saturation, or null
randomise: {}          # plant.truth parameter: [low, high], redrawn per episode and env copy
