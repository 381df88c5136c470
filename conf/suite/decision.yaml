# A second validation suite, for deciding between recipes (docs/evaluation.md), never for selection
# inside a run: evaluated once on each arm's kept policy as a report suite
# (trainer.report_suites=[test, decision]). Where two arms differ in what they may select (e.g.
# trainer.select_from), the selection suite's own score favours the arm with more candidates, so
# the decision reads this suite instead. The test suite's groups at other values, disjoint case by
# case from test, validation and validation_groups and from the training case
# (tests/test_suites.py). Written for the paper's plant and reference: truth m=0.8, c_lin=0,
# c_quad=2.2, k=5.5, b=1.5; y = sin t − 1 (conf/reference/sine.yaml). x̂0 = x0 throughout.
name: decision
plant: mass_spring_damper
groups:
  grid:          # x1 on ±0.6, ±1.8 (off the others' ±0.25 … ±1.75, integers and halves), x2 on
    #              the integers −2 … 2: 20 starts over the operating region
    grid: {x1: [-1.8, 1.8, 4], x2: [-2.0, 2.0, 5]}
  plants:        # between validation_groups' (±12.5 %, ±25 %) and the test's (±15 %, ±30 %)
    x0: [0.0, 0.0]
    cases:
      - {name: m=0.69, plant: {truth: {m: 0.69}}}
      - {name: m=0.91, plant: {truth: {m: 0.91}}}
      - {name: c_quad=1.595, plant: {truth: {c_quad: 1.595}}}
      - {name: c_quad=2.805, plant: {truth: {c_quad: 2.805}}}
      - {name: b=1.0875, plant: {truth: {b: 1.0875}}}
      - {name: b=1.9125, plant: {truth: {b: 1.9125}}}
  references:    # the test's kinds (amplitude, frequency, offset, a smooth step) at other values
    x0: [0.0, 0.0]
    cases:
      - {name: amplitude=0.7, reference: {name: sine, amplitude: 0.7}}
      - {name: omega=1.8, reference: {name: sine, omega: 1.8}}
      - {name: offset=0.25, reference: {name: sine, offset: 0.25}}
      - {name: smooth_step_half, reference: {name: smooth_step, end: 0.5, t0: 1.5}}
