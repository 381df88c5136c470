# TorchRL DDPGLoss with target actor and critic (paper Sec. IV), TD(0) targets.
name: ddpg             # ddpg | td3 (loss=td3)
gamma: 1.0
loss_function: l2
# A transition truncated by the horizon (not terminated) bootstraps from its successor.
bootstrap_on_truncation: true
