# The "is the SMC structure worth it" ablation: the trunk of smc_head.yaml with the same widths
# (the same budget: 3x512 ReLU, a 64-unit linear layer), whose last layer outputs u1 directly;
# no sigma, no sign, no bound.
name: mlp
hidden: [512, 512, 512]
linear: 64
