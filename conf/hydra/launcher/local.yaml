# Parallel sweep jobs on this machine (hydra-joblib-launcher):
#   python scripts/train.py -m +exp=ablate_qu hydra/launcher=local
# n_jobs -1: one job per core (joblib counts the cores this process may use). Each job runs
# torch on `threads` (1) intra-op threads, and joblib's loky workers cap OpenMP/BLAS threads
# at cores // n_jobs, so the jobs do not oversubscribe the machine.
defaults:
  - joblib
n_jobs: -1
backend: loky
