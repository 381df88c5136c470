- +exp=robust
- env.q=[1.0,0.1]
- loss.loss_function=smooth_l1
- 'env.reference_draws={sine: {amplitude: [0.5, 1.8], omega: [0.5, 2.2], offset: [-1.5,
  0.5]}, smooth_step: {weight: 0.25, end: [-1, 1]}}'
- trainer.progress=false
- seed=3
