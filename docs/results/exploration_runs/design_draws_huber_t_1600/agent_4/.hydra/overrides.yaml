- +exp=robust
- loss.loss_function=smooth_l1
- env.features=[e,x,x_hat,ref,t]
- actor.inputs=[e,x,x_hat,ref]
- 'env.reference_draws={design: {weight: 1.25}, sine: {amplitude: [0.5, 1.8], omega:
  [0.5, 2.2], offset: [-1.5, 0.5]}, smooth_step: {weight: 0.25, end: [-1, 1]}}'
- trainer.checkpoint_every=80
- trainer.progress=false
- seed=4
