"""Initial states of the coupled plants: x0 fixed or drawn uniformly from a box, x̂0 = x0
unless given (paper: the simplified plant starts where the original does)."""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import Tensor


class Starts:
    def __init__(
        self,
        x0: Sequence[float],
        xhat0: Sequence[float] | None,
        box: tuple[Sequence[float], Sequence[float]] | None,
        dtype: torch.dtype,
    ) -> None:
        self.x0 = torch.tensor(list(x0), dtype=dtype)
        self.xhat0 = None if xhat0 is None else torch.tensor(list(xhat0), dtype=dtype)
        self.box = None if box is None else tuple(torch.tensor(list(b), dtype=dtype) for b in box)

    def draw(self, count: int, generator: torch.Generator) -> Tensor:
        """Stacked initial states [count, 2, n] (the box's draws come from `generator`)."""
        if self.box is None:
            x0 = self.x0.expand(count, -1)
        else:
            low, high = self.box
            u = torch.rand(count, low.shape[0], generator=generator, dtype=low.dtype)
            x0 = low + (high - low) * u
        xhat0 = x0 if self.xhat0 is None else self.xhat0.expand(count, -1)
        return torch.stack([x0, xhat0], dim=-2)
