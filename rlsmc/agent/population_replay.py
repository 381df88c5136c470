"""A population's replay buffers: one [K, capacity, …] storage, each agent's own rows, write
cursor and sampling generator, so that agent k stores and samples exactly what its single run's
TensorDictReplayBuffer(LazyTensorStorage(capacity), RandomSampler(), generator) would: rows
written in order at a cursor that wraps at capacity, a batch of
torch.randint(0, len, (batch_size,), generator) indices drawn only when the agent updates."""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import Tensor

# replay key -> the step tensordict's key (the transitions rlsmc.agent.factory.STORED_KEYS names)
FIELDS = {
    "observation": "observation",
    "action": "action",
    "next_observation": ("next", "observation"),
    "reward": ("next", "reward"),
    "done": ("next", "done"),
    "terminated": ("next", "terminated"),
    "truncated": ("next", "truncated"),
}


class PopulationReplay:
    def __init__(self, capacity: int, batch_size: int, seeds: Sequence[int], device) -> None:
        self.capacity, self.batch_size, self.device = int(capacity), int(batch_size), device
        self.generators = [torch.Generator().manual_seed(int(s)) for s in seeds]
        K = len(seeds)
        self.lengths = torch.zeros(K, dtype=torch.int64)
        self.cursors = torch.zeros(K, dtype=torch.int64)
        self.storage: dict[str, Tensor] = {}

    def extend(self, rows: dict[str, Tensor], stored: Tensor) -> None:
        """Append agent k's rows rows[key][k, i] where stored[k, i] ([K, B] bool), in order."""
        stored = stored.cpu()
        if not self.storage:  # zeros, not empty: never-written rows hold no arbitrary bytes
            K = stored.shape[0]
            for key, value in rows.items():
                shape = (K, self.capacity, *value.shape[2:])
                self.storage[key] = torch.zeros(shape, dtype=value.dtype, device=self.device)
        agent = torch.arange(stored.shape[0]).unsqueeze(1).expand_as(stored)
        position = (self.cursors.unsqueeze(1) + stored.long().cumsum(1) - 1) % self.capacity
        k, pos = agent[stored], position[stored]
        for key, value in rows.items():
            self.storage[key][k, pos] = value[stored.to(value.device)].to(self.device)
        count = stored.long().sum(1)
        self.cursors = (self.cursors + count) % self.capacity
        self.lengths = torch.clamp(self.lengths + count, max=self.capacity)

    def sample(self, mask: Sequence[bool]) -> dict[str, Tensor]:
        """A batch [K, batch_size, …]: agent k's indices drawn from its generator when mask[k]
        (the others' rows are index 0, for a loss that is masked out)."""
        index = torch.zeros(len(mask), self.batch_size, dtype=torch.int64)
        for k, on in enumerate(mask):
            if on:
                n = int(self.lengths[k])
                index[k] = torch.randint(0, n, (self.batch_size,), generator=self.generators[k])
        index = index.to(self.device)
        agent = torch.arange(len(mask), device=self.device).unsqueeze(1)
        return {key: value[agent, index] for key, value in self.storage.items()}

    def state_dict(self) -> dict:
        return {
            "storage": dict(self.storage),
            "lengths": self.lengths,
            "cursors": self.cursors,
            "generators": [g.get_state() for g in self.generators],
        }

    def load_state_dict(self, state: dict) -> None:
        self.storage = {k: v.to(self.device) for k, v in state["storage"].items()}
        self.lengths, self.cursors = state["lengths"].clone(), state["cursors"].clone()
        for g, s in zip(self.generators, state["generators"], strict=True):
            g.set_state(s)
