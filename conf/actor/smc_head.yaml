# Paper Fig. 1: three 512-unit ReLU layers, a 64-unit linear layer, a 2-unit layer (r, mu_raw),
# then the custom head u1 = -r - mu*sign(sigma), mu = mu_scale*squash(mu_raw), sigma = sum a_i e_i.
# The input width comes from the env's observation spec.
name: smc_head         # smc_head | mlp (actor=mlp: plain MLP outputting u1, no SMC structure)
hidden: [512, 512, 512]
linear: 64
squash: tanh           # tanh (mu in (-s, s): sign of g unknown) | sigmoid (mu in (0, s))
mu_scale: 1.0
inputs: null           # the features of env.features the trunk reads (null: all; σ reads e)
