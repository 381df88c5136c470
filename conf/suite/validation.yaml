# Validation suite (docs/evaluation.md): the periodic evaluation during training and the model
# selection of trainer.keep=best (trainer.selection_suite=validation). Disjoint from the test
# suite (conf/suite/test.yaml): no start on the test grid, plants and references near the
# training ones (the test's are further off). Written for the paper's plant and reference:
# truth m=0.8, c_lin=0, c_quad=2.2, k=5.5, b=1.5; y = sin t − 1 (conf/reference/sine.yaml).
name: validation
plant: mass_spring_damper
groups:
  starts:        # the run's reference and truth, x̂0 = x0
    cases:
      - {name: train_start, x0: [0.0, 0.0]}
      - {name: "[1,0]", x0: [1.0, 0.0]}
      - {name: "[-1,0.5]", x0: [-1.0, 0.5]}
      - {name: "[0.5,-1.5]", x0: [0.5, -1.5]}
      - {name: "[-1.5,-1]", x0: [-1.5, -1.0]}
      - {name: "[1.5,1]", x0: [1.5, 1.0]}
  plants:        # inside a plausible training range: m −5 %, c_quad +10 %
    x0: [0.0, 0.0]
    cases:
      - {name: m=0.76, plant: {truth: {m: 0.76}}}
      - {name: c_quad=2.42, plant: {truth: {c_quad: 2.42}}}
  references:    # near the training sine: amplitude +20 %, omega +25 %
    x0: [0.0, 0.0]
    cases:
      - {name: amplitude=1.2, reference: {name: sine, amplitude: 1.2}}
      - {name: omega=1.25, reference: {name: sine, omega: 1.25}}
