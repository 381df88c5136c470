"""A Stable-Baselines3 actor as a plain torch module, obs [B, d] float32 -> u1 [B, 1]: the
deterministic action SB3's `predict(obs, deterministic=True)` returns, so that the peer's
exported policy (policy_io.save_policy) runs without SB3.

SB3's off-policy actors act in [−1, 1] (a final tanh); its policy maps that to the action box
[low, high] (`unscale_action`: low + (a + 1)(high − low)/2) and clips. TD3: a = mu(obs), mu an
MLP ending in tanh. SAC: a = tanh(mean), mean = mu(latent_pi(obs)) — the squashed Gaussian's
deterministic action. The feature extractor is SB3's FlattenExtractor, the identity on [B, d].
"""

from __future__ import annotations

import torch
from torch import Tensor, nn


class PeerActor(nn.Module):
    """u1 = clamp(low + (a + 1)(high − low)/2, low, high), a = net(obs) ∈ [−1, 1]; `net` is a
    Sequential of Linear / ReLU layers ending in Tanh."""

    def __init__(self, net: nn.Sequential, low: float, high: float) -> None:
        super().__init__()
        self.net = net
        self.register_buffer("low", torch.tensor([float(low)]))
        self.register_buffer("high", torch.tensor([float(high)]))

    def forward(self, obs: Tensor) -> Tensor:
        a = self.net(obs)
        u1 = self.low + 0.5 * (a + 1.0) * (self.high - self.low)
        return torch.minimum(torch.maximum(u1, self.low), self.high)


def peer_actor(model) -> PeerActor:
    """The live SB3 model's actor (its modules shared, not copied) as a PeerActor."""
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
    return PeerActor(net, float(space.low[0]), float(space.high[0])).to(model.device)


def layer_spec(module: PeerActor) -> list[dict]:
    """The layers of `module.net` in order ({"linear": [in, out]} or {"activation": name}): what
    rebuilds the network from a weights-only state dict (policy.json)."""
    spec = []
    for layer in module.net:
        if isinstance(layer, nn.Linear):
            spec.append({"linear": [layer.in_features, layer.out_features]})
        elif isinstance(layer, nn.ReLU | nn.Tanh):
            spec.append({"activation": type(layer).__name__.lower()})
        else:
            raise TypeError(f"layer_spec: unexpected layer {layer!r}")
    return spec
