"""Soft target-network update (DDPG's Polyak average), as one foreach kernel."""

from __future__ import annotations

import torch
from torchrl.objectives import SoftUpdate


class ForeachSoftUpdate(SoftUpdate):
    """SoftUpdate (θ' ← θ' + τ(θ − θ'), DDPG's Polyak average) as one torch._foreach_lerp_ over
    flat tensor lists: SoftUpdate.step rebuilds its source/target TensorDicts on every call.
    Same lerp kernel and weight (1 − eps), so the targets are bitwise those of SoftUpdate. The
    lists are taken at the first step, after a checkpoint's load_state_dict."""

    _pairs: tuple[list[torch.Tensor], list[torch.Tensor]] | None = None

    def step(self) -> None:
        if self._pairs is None:
            sources, targets = [], []
            for key, source in self._sources.items(True, True):
                key = key if isinstance(key, tuple) else (key,)
                target = self._targets.get(("target_" + key[0], *key[1:]))
                sources.append(source.data)
                targets.append(target.data)
            self._pairs = (targets, sources)
        torch._foreach_lerp_(*self._pairs, 1 - self.eps)
