"""rlsmc: sliding-mode control fused with a DDPG correction."""
