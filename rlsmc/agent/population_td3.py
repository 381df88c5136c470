"""What TD3 (loss=td3) adds to a population's update: each agent's twin critics stacked, and the
target policy smoothing drawn from each agent's own generator.

TorchRL's TD3Loss does not train the critic module it is given: it holds `num_qvalue_nets`
copies whose parameters it resamples at construction (uniform between each tensor's min and max,
from the global generator), in `loss.qvalue_network_params` [nq, …]. The population reads those
(`loss_critics`), stacks the K·nq networks (row k·nq + i: agent k's copy i) and writes them back
for agent k's exports (`write_loss_critics`). Its normal draws for the smoothing noise
(`torch.randn_like(action)`, one per update, from the global generator) come from the generator
the single run's loop draws from: the one its OU noise draws from (population_noise.py), so
agent k draws the very numbers its single run draws, in the same order.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence

import torch
from torch import Tensor, nn


class TwinCritics(nn.Module):
    """K agents' nq critics as one module: (obs [K, N, d], action [K, N, a]) -> [K, nq, N, 1]."""

    def __init__(self, stacked: nn.Module, copies: int) -> None:
        super().__init__()
        self.stacked, self.copies = stacked, int(copies)

    def forward(self, obs: Tensor, action: Tensor) -> Tensor:
        K, nq = obs.shape[0], self.copies

        def repeat(x: Tensor) -> Tensor:
            return x.unsqueeze(1).expand(K, nq, *x.shape[1:]).reshape(K * nq, *x.shape[1:])

        out = self.stacked(repeat(obs), repeat(action))
        return out.view(K, nq, *out.shape[1:])

    def first(self, obs: Tensor, action: Tensor) -> Tensor:
        """Each agent's first critic Q_{k,1} [K, N, 1] (TD3Loss's actor loss reads only it),
        with parameters detached: the actor's loss moves no critic."""
        params = {name: p.detach()[:: self.copies] for name, p in self.stacked.named_parameters()}
        return torch.func.functional_call(self.stacked, params, (obs, action))


def loss_critics(loss: nn.Module, critic: nn.Module) -> list[nn.Module]:
    """The nq critics `loss` (a TD3Loss) trains, as copies of its critic module `critic`."""
    params = loss.qvalue_network_params
    out = []
    for i in range(params.batch_size[0]):
        net = copy.deepcopy(critic)
        state = {".".join(key[1:]): params[key][i].detach() for key in params.keys(True, True)}
        net.load_state_dict(state)
        out.append(net)
    return out


def write_loss_critics(loss: nn.Module, states: Sequence[dict[str, Tensor]], target: bool) -> None:
    """Copy i's state dict (the critic module's layout) into the loss's critics (or targets)."""
    params = loss.target_qvalue_network_params if target else loss.qvalue_network_params
    with torch.no_grad():
        for key in params.keys(True, True):
            name = ".".join(key[1:])
            params[key].copy_(torch.stack([s[name] for s in states]))


class TargetSmoothing:
    """TD3's target policy noise clip(σ·N(0, 1), ±c) [K, N, a], agent k's from generator k;
    agents not updating draw nothing (their single runs make no update)."""

    def __init__(
        self, generators: Sequence[torch.Generator], policy_noise: float, noise_clip: float
    ) -> None:
        self.generators = list(generators)
        self.policy_noise, self.noise_clip = float(policy_noise), float(noise_clip)

    def __call__(self, like: Tensor, moving: Sequence[bool]) -> Tensor:
        shape = like.shape[1:]
        draws = [
            torch.randn(shape, generator=g) if on else torch.zeros(shape)
            for g, on in zip(self.generators, moving, strict=True)
        ]
        noise = torch.stack(draws).to(like.device, like.dtype)
        return (noise * self.policy_noise).clamp(-self.noise_clip, self.noise_clip)
