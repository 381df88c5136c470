# The SMC head with r affine in the nominal law (docs/training.md): u1 = -r0 - rho*u_hat - mu*sign(sigma),
# rho = gain_scale*tanh(rho_raw), from a trunk that reads only the features `inputs` (outputs r0,
# mu_raw, rho_raw). The correction the plant needs is u1* = (g_hat/g - 1)*u_hat + (f_hat - f)/g:
# a gain on u_hat plus a function of x, so with inputs [e, x] the reference enters u1 only
# through u_hat, as it enters u1*. env.features must hold e, u_hat and the inputs.
name: smc_affine
hidden: [512, 512, 512]
linear: 64
squash: tanh
mu_scale: 1.0
gain_scale: 0.5        # |rho| < 0.5: the true input gain within 1/1.5 .. 1/0.5 of the model's
inputs: [e, x]
