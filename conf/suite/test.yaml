# Test suite (docs/evaluation.md): for reporting only, never for selection; disjoint from the
# validation suite and from the training case (x0 = [0, 0] with the run's reference and truth).
# Written for the paper's plant and reference: truth m=0.8, c_lin=0, c_quad=2.2, k=5.5, b=1.5;
# y = sin t − 1 (conf/reference/sine.yaml). x̂0 = x0 throughout.
name: test
plant: mass_spring_damper
groups:
  grid:          # starts over the operating region [−2, 2]²: the 8 × 8 cell centres ±0.25 … ±1.75
    grid: {x1: [-1.75, 1.75, 8], x2: [-1.75, 1.75, 8]}
  paper_start:   # paper Fig. 6
    cases:
      - {name: "[2,-1]", x0: [2.0, -1.0]}
  plants:        # off the training truth: m ±15 %, c_quad ±30 %, b ±30 %
    x0: [0.0, 0.0]
    cases:
      - {name: m=0.68, plant: {truth: {m: 0.68}}}
      - {name: m=0.92, plant: {truth: {m: 0.92}}}
      - {name: c_quad=1.54, plant: {truth: {c_quad: 1.54}}}
      - {name: c_quad=2.86, plant: {truth: {c_quad: 2.86}}}
      - {name: b=1.05, plant: {truth: {b: 1.05}}}
      - {name: b=1.95, plant: {truth: {b: 1.95}}}
  references:    # other than the training sine: amplitude, frequency, offset, a smooth step
    x0: [0.0, 0.0]
    cases:
      - {name: amplitude=1.5, reference: {name: sine, amplitude: 1.5}}
      - {name: omega=2, reference: {name: sine, omega: 2.0}}
      - {name: offset=0, reference: {name: sine, offset: 0.0}}
      - {name: smooth_step, reference: {name: smooth_step}}   # 0 -> 1 around t = 1 s
