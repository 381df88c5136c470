# Stable-Baselines3 SAC at its defaults (MlpPolicy [256, 256], lr 3e-4, batch 256, gamma 0.99,
# automatic entropy coefficient).
algo: sac
