# Hyper-parameter search with hydra-optuna-sweeper (TPE) on the value scripts/train.py returns:
# the final deterministic RMS e1 from the training start (lower is better; a failed or diverged
# trial returns None and is recorded as failed). Combine with a launcher for parallel trials:
#   python scripts/train.py -m +exp=paper_improved hydra/sweeper=optuna_search \
#       hydra/launcher=local hydra.sweeper.n_jobs=2 trainer.episodes=50 'hydra.sweep.subdir=${hydra.job.num}'
# (name trials by number: the default subdir spells out the sampled floats and passes the
# file-name limit; conf/train.yaml's hydra.sweep.subdir outranks a sweeper config's.)
# Results: <sweep dir>/optimization_results.yaml (best_params, best_value).
defaults:
  - optuna
direction: minimize
study_name: rlsmc
storage: null
n_trials: 20
n_jobs: 1            # trials launched per batch (set to the launcher's parallelism)
max_failure_rate: 1.0
sampler:
  seed: 0
params:
  optim.actor_lr: tag(log, interval(1.0e-5, 1.0e-3))
  optim.critic_lr: tag(log, interval(1.0e-4, 1.0e-2))
  optim.tau: tag(log, interval(1.0e-3, 5.0e-2))
  exploration.sigma: interval(0.02, 0.5)
  actor.mu_scale: choice(0.5, 1.0, 2.0)
