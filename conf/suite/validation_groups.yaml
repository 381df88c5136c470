# A validation suite with the test suite's groups (docs/evaluation.md): the same kinds of case —
# starts over the operating region, true plants off the training range, references other than
# the training sine — at other values, so that selection sees what the report measures, disjoint
# from the test suite (conf/suite/test.yaml) case by case. With
# trainer.selection_key=[mean_group_median_rms_e1, p90_rms_e1] each group weighs the same (the
# 10-case `validation` suite is 6 starts, 2 near plants and 2 near references: its median and p90
# are those of the starts). Written for the paper's plant and reference: truth m=0.8, c_lin=0,
# c_quad=2.2, k=5.5, b=1.5; y = sin t − 1 (conf/reference/sine.yaml). x̂0 = x0 throughout.
name: validation_groups
plant: mass_spring_damper
groups:
  grid:          # x1 on the integers −2 … 2, x2 on ±0.5, ±1.5: off the test grid (±0.25 … ±1.75
    #              in both) and off [2, −1]
    grid: {x1: [-2.0, 2.0, 5], x2: [-1.5, 1.5, 4]}
  plants:        # just off the training range (m ±10 %, c_quad, b ±20 %), short of the test's
    #              (m ±15 %, c_quad, b ±30 %): m ±12.5 %, c_quad, b ±25 %
    x0: [0.0, 0.0]
    cases:
      - {name: m=0.70, plant: {truth: {m: 0.70}}}
      - {name: m=0.90, plant: {truth: {m: 0.90}}}
      - {name: c_quad=1.65, plant: {truth: {c_quad: 1.65}}}
      - {name: c_quad=2.75, plant: {truth: {c_quad: 2.75}}}
      - {name: b=1.125, plant: {truth: {b: 1.125}}}
      - {name: b=1.875, plant: {truth: {b: 1.875}}}
  references:    # the test's kinds (amplitude, frequency, offset, a smooth step) at other values
    x0: [0.0, 0.0]
    cases:
      - {name: amplitude=1.3, reference: {name: sine, amplitude: 1.3}}
      - {name: omega=1.6, reference: {name: sine, omega: 1.6}}
      - {name: offset=-0.5, reference: {name: sine, offset: -0.5}}
      - {name: smooth_step_down, reference: {name: smooth_step, end: -1.0, t0: 2.0}}
