# Simulation contract: sample time ts, `substeps` integrator steps per sample (nominal law
# recomputed each substep, u1 held over the sample), float64 plant state.
ts: 0.1
substeps: 10
integrator: rk4        # rk4 | euler
dtype: float64         # float64 | float32
batch_size: 1          # parallel copies of the coupled plants in one env
horizon: 70            # N samples per episode (7 s at ts = 0.1)
# Reward r = -sum q_i |e_i|^p - q_u u1^2 at the next sample (paper Sec. V: -e1^2 - e2^2, p = 2).
q: [1.0, 1.0]
q_u: 0.0
error_power: 2.0       # p in (0, 2]: 1 keeps the cost's slope at small errors (docs/training.md)
# Episode ends early when the reward (step) or the running return (return) falls below `bound`.
bound: -20.0
bound_on: step         # step | return
# Initial states: x0 fixed, or drawn uniformly from [x0_low, x0_high] when both are set.
x0: [0.0, 0.0]
xhat0: null            # null: the simplified plant starts where the original does
x0_low: null
x0_high: null
# Observation, in order: e (the paper's), x, x_hat, x_hat_next (x̂ one sample ahead), ref (y and
# its derivatives), t, u_hat, d_hat (the last sample's uncertainty estimate; docs/training.md).
features: [e]
# |state| above this, or a non-finite state or action, ends the episode as diverged.
divergence_bound: 1000.0
compile: false         # true: torch.compile the sample step (integrator + laws), docs/bench
# Per episode and copy, a reference drawn from a family instead of `reference` (null: off), e.g.
# {sine: {amplitude: [0.7, 1.5], omega: [0.7, 2.0]}, smooth_step: {weight: 0.25, end: [0, 1]}}:
# class by weight, each [low, high] field uniform (rlsmc/dynamics/reference_draws.py).
reference_draws: null
