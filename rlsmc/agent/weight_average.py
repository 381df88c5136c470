"""An exponential moving average of the actor's weights (trainer.policy_average; Polyak–Ruppert
averaging of the iterates): the weights that are evaluated, selected on and exported, while the
updates go on training the current ones.

After every update, avg ← avg + w (θ − avg) with w = trainer.policy_average: the average weighs
the update n steps back by w (1 − w)^n, a window of ≈ 1/w updates. Nothing in training reads it
(no gradient, no RNG), so a run trains exactly as without it; only what is evaluated and kept
changes. For a population's stacked actor (leading agent dimension K) `update(rows)` moves only
the rows of the agents updated at that step, as each agent's single run would.
"""

from __future__ import annotations

import copy

import torch
from torch import Tensor, nn


class WeightAverage:
    """The average of `net`'s parameters (`module`: a copy of `net` holding it; its buffers are
    net's at construction: the actors' are constants)."""

    def __init__(self, net: nn.Module, weight: float) -> None:
        if not 0.0 < weight <= 1.0:
            raise ValueError(f"weight={weight}: must be in (0, 1]")
        self.weight = float(weight)
        self.module = copy.deepcopy(net).requires_grad_(False)
        self._averaged = [p.data for p in self.module.parameters()]
        self._current = [p.data for p in net.parameters()]

    def update(self, rows: Tensor | None = None) -> None:
        """One step of the average towards the current weights; `rows` (bool [K]): a stacked
        network's agents that take the step (the others' rows stay as they are)."""
        with torch.no_grad():
            if rows is None:
                torch._foreach_lerp_(self._averaged, self._current, self.weight)
                return
            w = rows.to(self._averaged[0].dtype) * self.weight
            for avg, cur in zip(self._averaged, self._current, strict=True):
                avg.lerp_(cur, w.reshape(-1, *[1] * (avg.dim() - 1)))

    def state_dict(self) -> dict[str, Tensor]:
        return {k: v.detach().clone() for k, v in self.module.state_dict().items()}

    def load_state_dict(self, state: dict[str, Tensor]) -> None:
        self.module.load_state_dict(state)
