seed: 2
device: cpu
threads: 1
debug: false
tags:
- robust
- d_hat
eval:
  x0:
  - 0.0
  - 0.0
  xhat0: null
  horizon: 70
  settle_delta: 0.05
  reach_band: 0.05
  compile: false
  starts:
    train_start:
    - 0.0
    - 0.0
    generalisation:
    - 2.0
    - -1.0
paths:
  output_dir: /work/explore/peers_p1/sac/seed_2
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
  - 0.1
  q_u: 0.0
  error_power: 1.0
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
  - d_hat
  divergence_bound: 1000.0
  compile: false
  reference_draws:
    design:
      weight: 1.25
    sine:
      amplitude:
      - 0.5
      - 1.8
      omega:
      - 0.5
      - 2.2
      offset:
      - -1.5
      - 0.5
    smooth_step:
      weight: 0.25
      end:
      - -1
      - 1
actor:
  name: smc_head
  hidden:
  - 128
  - 128
  linear: 32
  squash: tanh
  mu_scale: 1.0
  inputs:
  - e
  - x
  - x_hat
  - ref
  - d_hat
critic:
  inputs: null
  obs_hidden:
  - 128
  action_hidden:
  - 128
  joint_hidden:
  - 128
  - 128
exploration:
  sigma: 0.1
  theta: 0.15
  dt: 0.01
  eps_init: 1.0
  eps_end: 1.0
  annealing_steps: 1000
loss:
  name: ddpg
  gamma: 0.98
  loss_function: smooth_l1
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
  lr_decay_to: 1.0
  lr_decay_from: 0.5
  bf16_autocast: false
trainer:
  episodes: 3200
  updates_per_step: 8
  warmup_steps: 70
  eval_every: 20
  threshold_rms_e1: 0.1
  keep: best
  selection_suite: validation_groups
  selection_key:
  - mean_group_median_rms_e1
  - p90_rms_e1
  report_suites:
  - test
  select_from: 0
  policy_average: 0
  population: 1
  population_seeds: null
  population_values: {}
  checkpoint_every: 160
  resume: null
  progress: false
logger:
  enabled: true
  figures: true
  figure_every: 10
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
peer:
  total_timesteps: null
  action_bound: 20.0
  action_noise_std: null
  vec_env: batched
  kwargs:
    gradient_steps: 8
  algo: sac
