# Ornstein-Uhlenbeck noise added to u1 while collecting (paper: sigma = 0.1):
# n <- n + theta*(mu - n)*dt + sigma*sqrt(dt)*N(0, 1); reset at each episode start.
sigma: 0.1
theta: 0.15
dt: 0.01
# Multiplier annealed linearly from eps_init to eps_end over annealing_steps env steps.
eps_init: 1.0
eps_end: 1.0
annealing_steps: 1000
