"""Networks with a leading population dimension: K agents' copies of one network as one module.

`stack_networks(nets)` deep-copies the first network and replaces each of its nn.Linear layers
by an EnsembleLinear holding the K networks' layers stacked (weight [K, out, in], bias [K, out]:
the nn.Linear layout with a leading K). Everything else (ReLU, the SMC head, σ from the observed
error, the critic's concatenation) acts on the last dimension and is shared, so the stacked
module maps [K, N, in] to [K, N, out] and agent k's slice of every parameter is exactly the
single network's state-dict entry (`agent_state`, `load_agent_state`).

Measured against tensordict's EnsembleModule and torch.func.stack_module_state + vmap on this
machine (benchmarks/population.py: `population_methods`): the batched matmuls are the fastest.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence

import torch
from torch import Tensor, nn


class EnsembleLinear(nn.Module):
    """K linear layers applied to K inputs at once: x [K, N, in] -> [K, N, out] (one baddbmm)."""

    def __init__(self, layers: Sequence[nn.Linear]) -> None:
        super().__init__()
        self.in_features, self.out_features = layers[0].in_features, layers[0].out_features
        self.weight = nn.Parameter(torch.stack([m.weight.detach() for m in layers]).clone())
        self.bias = nn.Parameter(torch.stack([m.bias.detach() for m in layers]).clone())

    def forward(self, x: Tensor) -> Tensor:
        return torch.baddbmm(self.bias.unsqueeze(-2), x, self.weight.transpose(-1, -2))


def stack_networks(nets: Sequence[nn.Module]) -> nn.Module:
    """One module of the K networks `nets` (same class and sizes), parameters stacked."""
    stacked = copy.deepcopy(nets[0])
    named = [dict(n.named_modules()) for n in nets]
    for name, module in list(stacked.named_modules()):
        if isinstance(module, nn.Linear):
            parent_name, _, child = name.rpartition(".")
            parent = stacked.get_submodule(parent_name) if parent_name else stacked
            setattr(parent, child, EnsembleLinear([n[name] for n in named]))
    return stacked


def population_size(stacked: nn.Module) -> int:
    return next(stacked.parameters()).shape[0]


def agent_state(stacked: nn.Module, k: int) -> dict[str, Tensor]:
    """Agent k's state dict in the single network's layout (parameters sliced, buffers shared)."""
    params = dict(stacked.named_parameters())
    return {
        name: (value[k] if name in params else value).detach().clone()
        for name, value in stacked.state_dict().items()
    }


def load_agent_state(stacked: nn.Module, k: int, state: dict[str, Tensor]) -> None:
    """Write a single network's state dict into agent k's slice."""
    with torch.no_grad():
        for name, param in stacked.named_parameters():
            param[k].copy_(state[name])
