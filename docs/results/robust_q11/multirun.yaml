hydra:
  run:
    dir: outputs/runs/${now:%Y-%m-%d}/${now:%H-%M-%S}_${hydra.job.override_dirname}
  sweep:
    dir: /work/explore/robust
    subdir: seed_${seed}
  launcher:
    _target_: hydra_plugins.hydra_joblib_launcher.joblib_launcher.JoblibLauncher
    n_jobs: 2
    backend: loky
    prefer: processes
    require: null
    verbose: 0
    timeout: null
    pre_dispatch: 2*n_jobs
    batch_size: auto
    temp_folder: null
    max_nbytes: null
    mmap_mode: r
  sweeper:
    _target_: hydra._internal.core_plugins.basic_sweeper.BasicSweeper
    max_batch_size: null
    params: null
  help:
    app_name: ${hydra.job.name}
    header: '${hydra.help.app_name} is powered by Hydra.

      '
    footer: 'Powered by Hydra (https://hydra.cc)

      Use --hydra-help to view Hydra specific help

      '
    template: '${hydra.help.header}

      == Configuration groups ==

      Compose your configuration from those groups (group=option)


      $APP_CONFIG_GROUPS


      == Config ==

      Override anything in the config (foo.bar=value)


      $CONFIG


      ${hydra.help.footer}

      '
  hydra_help:
    template: 'Hydra (${hydra.runtime.version})

      See https://hydra.cc for more info.


      == Flags ==

      $FLAGS_HELP


      == Configuration groups ==

      Compose your configuration from those groups (For example, append hydra/job_logging=disabled
      to command line)


      $HYDRA_CONFIG_GROUPS


      Use ''--cfg hydra'' to Show the Hydra config.

      '
    hydra_help: ???
  hydra_logging:
    version: 1
    formatters:
      simple:
        format: '[%(asctime)s][HYDRA] %(message)s'
    handlers:
      console:
        class: logging.StreamHandler
        formatter: simple
        stream: ext://sys.stdout
    root:
      level: INFO
      handlers:
      - console
    loggers:
      logging_example:
        level: DEBUG
    disable_existing_loggers: false
  job_logging:
    version: 1
    formatters:
      simple:
        format: '[%(asctime)s][%(name)s][%(levelname)s] - %(message)s'
    handlers:
      console:
        class: logging.StreamHandler
        formatter: simple
        stream: ext://sys.stdout
      file:
        class: logging.FileHandler
        formatter: simple
        filename: ${hydra.runtime.output_dir}/${hydra.job.name}.log
    root:
      level: INFO
      handlers:
      - console
      - file
    disable_existing_loggers: false
  env: {}
  mode: MULTIRUN
  searchpath: []
  callbacks:
    sweep_failures:
      _target_: rlsmc.runtime.cli.SweepFailures
  output_subdir: .hydra
  overrides:
    hydra:
    - hydra/launcher=local
    - hydra.launcher.n_jobs=2
    - hydra.sweep.dir=/work/explore/robust
    - hydra.sweep.subdir=seed_${seed}
    - hydra.mode=MULTIRUN
    task:
    - +exp=robust
    - seed=0,1,2,3,4
    - trainer.progress=false
  job:
    name: train
    chdir: false
    override_dirname: +exp=robust,seed=0,1,2,3,4,trainer.progress=false
    id: ???
    num: ???
    config_name: train
    env_set: {}
    env_copy: []
    config:
      override_dirname:
        kv_sep: '='
        item_sep: ','
        exclude_keys:
        - trainer.resume
        - policy.run_dir
  runtime:
    version: 1.3.8
    version_base: '1.3'
    cwd: /work/explore/code_robust
    config_sources:
    - path: hydra.conf
      schema: pkg
      provider: hydra
    - path: /work/explore/code_robust/conf
      schema: file
      provider: main
    - path: ''
      schema: structured
      provider: schema
    output_dir: ???
    choices:
      exp: robust
      figures: default
      logger: tensorboard
      trainer: default
      optim: adam
      buffer: default
      loss: ddpg
      exploration: ou
      critic: two_branch
      actor: smc_head
      env: default
      uncertainty: randomise
      smc: default
      reference: sine
      plant: mass_spring_damper
      hydra/env: default
      hydra/callbacks: null
      hydra/job_logging: default
      hydra/hydra_logging: default
      hydra/hydra_help: default
      hydra/help: default
      hydra/sweeper: basic
      hydra/launcher: local
      hydra/output: default
  verbose: false
seed: 0
device: cpu
threads: 1
debug: false
tags:
- robust
eval:
  x0: ${env.x0}
  xhat0: null
  horizon: ${env.horizon}
  settle_delta: 0.05
  reach_band: 0.05
  starts:
    train_start: ${env.x0}
    generalisation:
    - 2.0
    - -1.0
paths:
  output_dir: ${hydra:runtime.output_dir}
plant:
  name: mass_spring_damper
  truth:
    m: 0.8
    c_lin: 0.0
    c_quad: 2.2
    k: 5.5
    b: 1.5
  model:
    m: 1.0
    c_lin: 2.0
    c_quad: 0.0
    k: 5.0
    b: 0.0
  mismatch: 1.0
reference:
  name: sine
  amplitude: 1.0
  omega: 1.0
  phase: 0.0
  offset: -1.0
smc:
  surface:
  - 1.0
  - 1.0
  mu: 1.0
  oracle_eta: 1.0
  boundary_layer:
    gain: 15.0
    phi: 0.2
  super_twisting:
    k1: 11.0
    k2: 24.0
uncertainty:
  delta_f:
    amplitude: 0.0
    omega: 1.0
    linear: null
    cubic: null
  delta_g:
    amplitude: 0.0
    omega: 1.0
    tanh: null
  disturbance:
    constant: 0.0
    amplitude: 0.0
    omega: 1.0
  noise_std: 0.0
  saturation: null
  randomise:
    m:
    - 0.72
    - 0.88
    k:
    - 4.95
    - 6.05
    c_quad:
    - 1.76
    - 2.64
    b:
    - 1.2
    - 1.8
env:
  ts: 0.1
  substeps: 10
  integrator: rk4
  dtype: float64
  batch_size: 8
  horizon: 70
  q:
  - 1.0
  - 1.0
  q_u: 0.0
  bound: -20.0
  bound_on: step
  x0:
  - 0.0
  - 0.0
  xhat0: null
  x0_low:
  - -2.0
  - -2.0
  x0_high:
  - 2.0
  - 2.0
  features:
  - e
  - x
  - x_hat
  - ref
  divergence_bound: 1000.0
  compile: false
  reference_draws: null
actor:
  name: smc_head
  hidden:
  - 64
  - 64
  linear: 16
  squash: tanh
  mu_scale: 1.0
critic:
  obs_hidden:
  - 64
  action_hidden:
  - 64
  joint_hidden:
  - 64
  - 64
exploration:
  sigma: 0.1
  theta: 0.15
  dt: 0.01
  eps_init: 1.0
  eps_end: 1.0
  annealing_steps: 1000
loss:
  name: ddpg
  gamma: 1.0
  loss_function: l2
  bootstrap_on_truncation: false
buffer:
  capacity: 100000
  batch_size: 70
optim:
  actor_lr: 0.0001
  critic_lr: 0.001
  tau: 0.005
  weight_decay: 0.0
  grad_clip: null
  fused: true
  bf16_autocast: false
trainer:
  episodes: 800
  updates_per_step: 8
  warmup_steps: 70
  eval_every: 20
  threshold_rms_e1: 0.1
  keep: best
  selection_suite: validation
  report_suites:
  - test
  checkpoint_every: 0
  resume: null
  progress: false
logger:
  enabled: true
  figures: true
figures:
  write: true
  grid:
    x1:
    - -3.0
    - 3.0
    x2:
    - -3.0
    - 3.0
    points: 15
  mismatch_scales:
  - 0.0
  - 0.25
  - 0.5
  - 0.75
  - 1.0
  - 1.25
  - 1.5
