# Primary config of scripts/evaluate.py: the training config plus what to evaluate.
defaults:
  - train
  - _self_

controller: nominal    # nominal (u1 = 0) | oracle (SMC on the true plant) | policy (a trained run)
policy:
  run_dir: null        # with controller=policy: a run dir holding policy.pt and policy.json
