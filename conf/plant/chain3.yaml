# A third-order normal-form plant: x3' = -sum c_i x_i - sum d_i x_i^3 + gain*u.
name: polynomial_chain
truth: {c: [1.0, 3.0, 3.5], d: [0.4, 0.0, 0.0], gain: 0.8}
model: {c: [1.0, 3.0, 3.0], d: [0.0, 0.0, 0.0], gain: 1.0}
mismatch: 1.0
