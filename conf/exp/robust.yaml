# @package _global_
# The recommended recipe (issue 14, docs/results/exploration.md): a correction for the plant,
# not for one trajectory. paper_improved's observation and critic step with 128-wide networks
# (9.), trained over distributions and selected on validation:
# 1. starts drawn from the operating region [-2, 2]^2 (x_hat0 = x0);
# 2. the true plant's m, k within ±10 %, c_quad, b within ±20 % of the paper's truth, redrawn
#    per episode and env copy (the test suite's plants lie outside: m ±15 %, c_quad, b ±30 %);
# 3. 8 env copies with one update per transition (update-to-data ratio 1), 3,200 episodes since
#    8. (224,000 samples; as a population job ≈ 12 min of one core per seed, a single run ≈ 34
#    min: the README's fresh-clone run);
# 4. the reward weighs e2 by 0.1: -e1^2 - 0.1 e2^2, since 12. -|e1| - 0.1 |e2| (the reported
#    metric is RMS e1; the far starts' transients are large in e2) — with 3. the best of the runs
#    in exploration.md (E16-E19);
# 5. the critic observes the time t, the policy does not (env.features adds t, actor.inputs
#    leaves it out): with a terminal horizon the value is the (discounted, 10.) return over the
#    samples left, and the sine reference gives t away only up to 2 pi < 7 s (E31: every seed's cases no
#    worse than the nominal law, references 0.088 against 0.13; chosen on the validation suite);
# 6. the kept policy is the best periodic evaluation on a validation suite (since 8.
#    validation_groups, its groups' medians' mean, then p90; before, `validation`'s median, then
#    p90); the test suite is evaluated once on it (metrics.json: final.suites.test), never selects.
#    (Selecting by p90 over a validation suite with the region's corners was worse on the test
#    suite: docs/results/exploration.md, seventh session.)
# 7. both networks observe d_hat, the last sample's time-delay estimate of the lumped uncertainty
#    (docs/training.md): the policy sees what the plant it meets did, not only its state (E34;
#    adopted over E31, the same without d_hat, on fresh seeds 5-9 by the rule written before they
#    ran: validation p90 IQM 0.036 against 0.052, the medians' intervals overlapping).
# 8. references drawn per episode (env.reference_draws): the design sine on 1.25 of 2.5 weights,
#    other sines (amplitude 0.5-1.8, omega 0.5-2.2, offset -1.5-0.5) on 1, smooth steps on 0.25;
#    with them the Huber critic loss (loss.loss_function=smooth_l1: the l2 loss stalled on their
#    heavy-tailed returns, E3-E9) and 3,200 episodes (224,000 samples), selected on
#    validation_groups (the test suite's kinds of case at other values) by the mean of the groups'
#    medians, then p90 (E36/E37; adopted over E34 on fresh seeds 10-14 by the rule written before
#    they ran: exploration.md, "The confirmation on seeds 10-14").
# 9. 128-wide actor and critic (plant_base's are 64 wide; E38, adopted over E37 on fresh seeds
#    15-19 by the rule written before they ran: validation_groups p90 IQM 0.036 against 0.057,
#    the group medians' intervals overlapping; ~12 min of one core per seed as a population).
#    E37, the same at 64 wide, is `+exp=robust_e37`.
# 10. gamma = 0.98 (E41; a state's value looks ~50 of the 70 samples ahead), adopted over E38
#    (the same with gamma = 1, `+exp=robust_e38`) on fresh seeds 30-34 by the rule written before
#    they ran: validation_groups p90 IQM 0.030 against 0.040, the group medians' intervals
#    overlapping (exploration.md, "gamma = 0.98 against the recipe on seeds 30-34").
# 11. the kept policy is the average of the actor's weights over ~5,000 updates
#    (trainer.policy_average = 2e-4; E42): the same training, evaluated and selected on the
#    average instead of the noisy iterates; adopted over E41 (the same without it,
#    `+exp=robust_e41`) on seeds 30-34 by the rule written before it ran: validation_groups p90
#    IQM 0.0295 against 0.0297, the group medians' intervals overlapping (exploration.md, E42).
# 12. the reward's error term is -|e1| - 0.1 |e2| (env.error_power = 1; the paper's eq. 20 and
#    E42 square it): a quadratic is flat at zero, so a steady offset of 0.04 cost 0.0016 a sample
#    and the actor's gradient vanished with the error; with p = 1 the slope is q_i at every error
#    (docs/training.md). Adopted over E42 (the same with p = 2, `+exp=robust_e42`) on seeds 30-34
#    by the rule written before it ran (exploration.md, E46): decision-suite mean of the group
#    medians IQM 0.0026 [0.0018, 0.0033] against 0.0108 [0.0092, 0.0136]; on the test suite grid
#    0.0024, worst 0.0055, [2, -1] 0.0048 against E42's 0.012, 0.049, 0.017.
defaults:
  - plant_base
  - override /uncertainty: randomise
  - _self_
env:
  features: [e, x, x_hat, ref, t, d_hat]
  x0_low: [-2.0, -2.0]
  x0_high: [2.0, 2.0]
  batch_size: 8
  q: [1.0, 0.1]
  error_power: 1.0   # 12.
  reference_draws:
    design: {weight: 1.25}
    sine: {amplitude: [0.5, 1.8], omega: [0.5, 2.2], offset: [-1.5, 0.5]}
    smooth_step: {weight: 0.25, end: [-1, 1]}
uncertainty:
  randomise: {m: [0.72, 0.88], c_quad: [1.76, 2.64], k: [4.95, 6.05], b: [1.2, 1.8]}
actor:
  inputs: [e, x, x_hat, ref, d_hat]
  hidden: [128, 128]
  linear: 32
critic:
  obs_hidden: [128]
  action_hidden: [128]
  joint_hidden: [128, 128]
loss:
  loss_function: smooth_l1
  gamma: 0.98
trainer:
  episodes: 3200
  updates_per_step: 8
  eval_every: 20
  keep: best
  policy_average: 2.0e-4
  selection_suite: validation_groups
  selection_key: [mean_group_median_rms_e1, p90_rms_e1]
  report_suites: [test]
  progress: true
logger:
  figure_every: 10   # TensorBoard's closed-loop images at every 10th evaluation (metrics unchanged)
figures:
  write: true
tags: [robust, d_hat]
