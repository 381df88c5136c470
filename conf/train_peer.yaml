# Primary config of scripts/train_peer.py: the training config plus a Stable-Baselines3 peer at
# SB3's defaults (docs/baselines.md): python scripts/train_peer.py +exp=paper_improved peer=sac
defaults:
  - train
  - _self_
  - peer: td3

peer:
  # null: our sample budget, trainer.episodes × env.horizon × env.batch_size env samples.
  total_timesteps: null
  # SB3's TD3/SAC act in a box: u1 ∈ [−action_bound, action_bound]. The oracle's correction
  # u − û on +exp=paper stays below 13.7 from [0, 0] and [2, −1] (docs/baselines.md).
  action_bound: 20.0
  # TD3 only: Gaussian exploration noise, std in SB3's scaled action space [−1, 1]. null: SB3's
  # default, none (it explores by uniform random actions for its first learning_starts steps).
  action_noise_std: null
  # batched: the env.batch_size copies as one batched env (our TorchRL env behind SB3's VecEnv:
  # one transition call per step) | dummy: SB3's DummyVecEnv of PlantGyms (one call per copy).
  vec_env: batched
  # Extra keyword arguments of the SB3 constructor (empty: SB3's defaults), e.g.
  # peer.kwargs.learning_starts=10.
  kwargs: {}
