# Primary config of scripts/evaluate.py: the training config plus what to evaluate.
defaults:
  - train
  - suite: null        # suite=<name>: also evaluate on conf/suite/<name>.yaml (docs/evaluation.md)
  - _self_

# nominal (u1 = 0) | oracle (SMC on the true plant) | boundary_layer | super_twisting (baselines on
# the nominal model, gains under smc.<name>) | policy (the nominal law + a trained run's u1)
controller: nominal
policy:
  run_dir: null        # with controller=policy: a run dir holding policy.pt and policy.json
