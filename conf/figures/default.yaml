# The run's figures (rlsmc/reporting/figures.py, docs/evaluation.md): the paper's Fig. 4-6 and two
# robustness figures, as PNG under <run dir>/figures/ (with robustness.json) and as TensorBoard
# images. Training writes them at its end when `write` is true; scripts/figures.py for any run.
write: true
grid:                  # RMS e1 from x0 = (x1, x2, 0, ...) on a points x points grid: ONE rollout
  x1: [-3.0, 3.0]
  x2: [-3.0, 3.0]
  points: 15
mismatch_scales: [0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5]   # RMS e1 against plant.mismatch
