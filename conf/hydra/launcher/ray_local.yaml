# hydra-ray-launcher against a fresh local Ray instance (`address: local` starts one; give the
# address of a running cluster, e.g. hydra.launcher.ray.init.address=auto, to use that instead).
#   RAY_USAGE_STATS_ENABLED=0 python scripts/train.py -m +exp=ablate_qu hydra/launcher=ray_local
# One CPU per job (remote.num_cpus), matching `threads: 1`.
defaults:
  - ray
ray:
  init:
    address: local
  remote:
    num_cpus: 1
