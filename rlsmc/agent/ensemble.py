"""Networks with a leading population dimension: K agents' copies of one network as one module.

`stack_networks(nets)` deep-copies the first network and replaces each of its nn.Linear layers
by an EnsembleLinear holding the K networks' layers stacked (weight_t [K, in, out]: the
transposed weights, which baddbmm reads without a copy; bias [K, out]). Everything else (ReLU,
the SMC head, σ from the observed error, the critic's concatenation) acts on the last dimension
and is shared, so the stacked module maps [K, N, in] to [K, N, out], and agent k's slice of
every parameter (transposed back for a weight) is exactly the single network's state-dict entry
(`agent_state`, `load_agent_state`).

Measured against tensordict's EnsembleModule and torch.func.stack_module_state + vmap on this
machine (benchmarks/population.py, docs/bench/population.json): the batched matmuls are the
fastest, and in this transposed layout faster than K separate nn.Linear calls at 512 wide too
(the [K, out, in] layout was slower there: baddbmm then copies a transposed operand).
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
        weights = torch.stack([m.weight.detach().t() for m in layers])
        self.weight_t = nn.Parameter(weights.contiguous())
        self.bias = nn.Parameter(torch.stack([m.bias.detach() for m in layers]).clone())

    def forward(self, x: Tensor) -> Tensor:
        return torch.baddbmm(self.bias.unsqueeze(-2), x, self.weight_t)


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
    params, out = dict(stacked.named_parameters()), {}
    for name, value in stacked.state_dict().items():
        if name.endswith(".weight_t"):
            out[name.removesuffix("_t")] = value[k].t().clone()
        else:
            out[name] = (value[k] if name in params else value).detach().clone()
    return out


def load_agent_state(stacked: nn.Module, k: int, state: dict[str, Tensor]) -> None:
    """Write a single network's state dict into agent k's slice."""
    with torch.no_grad():
        for name, param in stacked.named_parameters():
            if name.endswith(".weight_t"):
                param[k].copy_(state[name.removesuffix("_t")].t())
            else:
                param[k].copy_(state[name])
