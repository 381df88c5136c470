# Inverted pendulum (rlsmc/dynamics/plants/pendulum.py): x2' = (grav/l) sin x1 − (b/(m l²)) x2 + u/(m l²).
# The model knows the sin nonlinearity but has the wrong mass and length (and no friction).
name: inverted_pendulum
truth: {m: 1.6, l: 0.8, b: 0.5, grav: 9.81}
model: {m: 1.0, l: 1.0, b: 0.0, grav: 9.81}
mismatch: 1.0
