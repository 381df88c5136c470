"""A Stable-Baselines3 actor as a plain torch module, obs [B, d] float32 -> u1 [B, 1]: the
deterministic action SB3's `predict(obs, deterministic=True)` returns, so that the peer's
exported policy (policy_io.save_policy: a rlsmc.agent.networks.SequentialActor) runs without
SB3.

SB3's off-policy actors act in [−1, 1] (a final tanh); its policy maps that to the action box
[low, high] (`unscale_action`: low + (a + 1)(high − low)/2) and clips. TD3: a = mu(obs), mu an
MLP ending in tanh. SAC: a = tanh(mean), mean = mu(latent_pi(obs)) — the squashed Gaussian's
deterministic action. The feature extractor is SB3's FlattenExtractor, the identity on [B, d].
"""

from __future__ import annotations

from torch import nn

from rlsmc.agent.networks import SequentialActor, layer_spec


def peer_actor(model) -> SequentialActor:
    """The live SB3 model's actor (its modules shared, not copied) as a SequentialActor."""
    from stable_baselines3 import SAC, TD3

    actor = model.actor
    if not isinstance(actor.features_extractor.flatten, nn.Flatten):
        raise TypeError("peer_actor: only SB3's FlattenExtractor (MlpPolicy) is supported")
    if isinstance(model, TD3):
        net = nn.Sequential(*actor.mu)
    elif isinstance(model, SAC):
        if actor.use_sde:
            raise TypeError("peer_actor: SAC with gSDE is not supported")
        net = nn.Sequential(*actor.latent_pi, actor.mu, nn.Tanh())
    else:
        raise TypeError(f"peer_actor: {type(model).__name__} is not TD3 or SAC")
    space = model.action_space
    obs_dim = int(model.observation_space.shape[0])
    layers = layer_spec(net)
    low, high = float(space.low[0]), float(space.high[0])
    return SequentialActor(obs_dim, layers, low, high, net=net).to(model.device)
