# Primary config of scripts/train.py. Experiments are deltas: python scripts/train.py +exp=paper
defaults:
  - _self_
  - plant: mass_spring_damper
  - reference: sine
  - smc: default
  - uncertainty: none
  - env: default
  - actor: smc_head
  - critic: two_branch
  - exploration: ou
  - loss: ddpg
  - buffer: default
  - optim: adam
  - trainer: default
  - logger: tensorboard
  - figures: default

seed: 0
device: cpu            # cpu | cuda
threads: 1             # torch intra-op threads (measured fastest for these sizes on 2 cores)
debug: false           # true: show tracebacks for configuration errors
tags: []               # free-form labels, set by experiments

# Deterministic evaluation (scripts/evaluate.py, and periodically during training).
eval:
  x0: ${env.x0}
  xhat0: null          # null: x0
  horizon: ${env.horizon}
  settle_delta: 0.05   # settling time: first t after which |e1| (and |x1 − y|) stays <= this
  reach_band: 0.05     # reaching time: first t with |σ| <= this, σ = Σ a_i e_i
  # true: a population's periodic evaluation (one batched rollout of all agents × cases) runs
  # its samples torch.compile'd as env.compile does (compiled once: pays off only over many
  # evaluations, docs/sweeps.md); single runs and final evaluations stay eager.
  compile: false
  # Named starts of the final evaluation written by training (metrics.json: final.<name>).
  starts:
    train_start: ${env.x0}
    generalisation: [2.0, -1.0]

paths:
  output_dir: ${hydra:runtime.output_dir}

hydra:
  callbacks:
    sweep_failures:   # a multirun with a failed job (see its failure.json) exits 1 at the end
      _target_: rlsmc.runtime.cli.SweepFailures
  run:
    dir: outputs/runs/${now:%Y-%m-%d}/${now:%H-%M-%S}_${hydra.job.override_dirname}
  sweep:
    dir: outputs/multirun/${now:%Y-%m-%d}/${now:%H-%M-%S}
    subdir: ${hydra.job.num}_${hydra.job.override_dirname}
  job:
    chdir: false
    config:
      override_dirname:
        exclude_keys: [trainer.resume, policy.run_dir]
