episodes: 200          # N_ep
updates_per_step: 1    # Algorithm 1: one update per env sample
warmup_steps: 70       # env steps collected before the first update (>= buffer.batch_size)
eval_every: 5          # episodes between deterministic evaluations (0: only at the end)
threshold_rms_e1: 0.1  # episodes_to_threshold: first evaluated episode with RMS e1 <= this
# Policy exported and finally evaluated: the last one, or the best periodic evaluation's
# (selected on RMS e1 from the training start; the generalisation start stays held out).
keep: last
# Held-out suites (conf/suite/, docs/evaluation.md). selection_suite: evaluated at every periodic
# evaluation (eval/<name>/… in TensorBoard), and keep=best selects by its overall aggregates in
# selection_key's order (the first decides, ties by the next) instead of the training start.
# report_suites: evaluated once, on the kept policy (metrics.json final.suites.<name>,
# suite_<name>.{json,md,png}); never used for selection.
selection_suite: null  # e.g. validation, validation_groups
# of median_rms_e1, p90_rms_e1, worst_rms_e1 (over all cases), mean_group_median_rms_e1 (the
# mean over the suite's groups of each group's median)
selection_key: [median_rms_e1, p90_rms_e1]
report_suites: []      # e.g. [test]
# keep=best keeps only a periodic evaluation at or after this episode (earlier ones are still
# evaluated and logged); none after it: the last policy is kept. 0: every evaluation competes.
select_from: 0
# The actor's weights averaged over the updates (avg <- avg + w (theta - avg) after each update,
# a window of ~1/w updates) are what is evaluated, selected and kept, while training goes on
# from the current ones (docs/training.md). 0: the current weights.
policy_average: 0.0
# A population: K independent agents trained in one process, batched (docs/sweeps.md); agent k
# writes <run dir>/agent_<k>/ exactly as the single run of seed population_seeds[k] (null:
# seed + k) and its per-agent values, e.g. population_values: {env: {q_u: [0, 0.1]}}.
population: 1
population_seeds: null
population_values: {}
checkpoint_every: 10   # episodes between checkpoints (0: none)
resume: null           # a run dir to continue
progress: true         # progress bar on stderr
