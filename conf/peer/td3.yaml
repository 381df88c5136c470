# Stable-Baselines3 TD3 at its defaults (MlpPolicy [400, 300], lr 1e-3, batch 256, gamma 0.99).
algo: td3
