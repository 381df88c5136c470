"""Learning: the TorchRL and gymnasium envs, the trainer (paper Algorithm 1), checkpoints."""
