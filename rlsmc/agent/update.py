"""One gradient update of the actor-critic (DDPG or TD3) from a sampled batch, and the replay
update that the trainer and the benchmarks both run (sample, update, count)."""

from __future__ import annotations

from typing import Protocol

import torch
from tensordict import TensorDictBase
from torchrl.objectives import SoftUpdate, TD3Loss

from rlsmc.agent.components import critic_params


class Updater:
    """The critic moves every call; the actor and the target networks every `policy_delay`-th
    (TD3's delayed update; 1 for DDPG). Only the losses are back-propagated — the loss output
    also carries pred_value and target_value. The actor loss reads detached critic parameters,
    so the critic's gradient is its value loss's alone."""

    def __init__(
        self,
        loss,
        opt_actor: torch.optim.Optimizer,
        opt_critic: torch.optim.Optimizer,
        target_updater: SoftUpdate,
        value_key: str,
        policy_delay: int,
        grad_clip: float | None,
        bf16_autocast: bool = False,
    ) -> None:
        self.loss, self.opt_actor, self.opt_critic = loss, opt_actor, opt_critic
        self.target_updater, self.value_key = target_updater, value_key
        self.policy_delay, self.grad_clip = policy_delay, grad_clip
        self.bf16_autocast = bf16_autocast
        self.params = {
            "actor": list(loss.actor_network_params.values(True, True)),
            "critic": critic_params(loss),
        }

    def __call__(self, batch: TensorDictBase, updates_done: int) -> dict[str, float] | None:
        """Update from `batch`, the `updates_done`-th update; None (nothing changed) if a loss is
        not finite."""
        with_actor = updates_done % self.policy_delay == 0
        device = batch.device.type if batch.device is not None else "cpu"
        # Opt-in: the networks' matrix multiplies in bfloat16 (fp32 weights, losses, Adam).
        with torch.autocast(device, dtype=torch.bfloat16, enabled=self.bf16_autocast):
            if with_actor:
                out = self.loss(batch)
                losses = {"loss_actor": out["loss_actor"], "loss_value": out[self.value_key]}
            else:
                value_loss = (
                    self.loss.value_loss if isinstance(self.loss, TD3Loss) else self.loss.loss_value
                )
                losses = {"loss_value": value_loss(batch)[0]}
        total = sum(losses.values())
        self.opt_actor.zero_grad(set_to_none=True)
        self.opt_critic.zero_grad(set_to_none=True)
        if not torch.isfinite(total):
            return None
        total.backward()
        if self.grad_clip is not None:
            for group in self.params.values():
                torch.nn.utils.clip_grad_norm_(group, float(self.grad_clip))
        self.opt_critic.step()
        if with_actor:
            self.opt_actor.step()
            self.target_updater.step()
        return {k: v.item() for k, v in losses.items()}


class UpdateCounts(Protocol):
    """What replay_update counts in (the trainer's Counters, the benchmarks' agent)."""

    updates: int
    skipped_updates: int


def replay_update(
    updater: Updater,
    buffer,
    counts: UpdateCounts,
    device: torch.device | str = "cpu",
) -> dict[str, float]:
    """One update of Algorithm 1: a batch sampled from the replay `buffer` (moved to `device`)
    and `updater` as the `counts.updates`-th update. Its losses back, and `counts.updates` moves
    on; a non-finite loss changes nothing, counts in `counts.skipped_updates` and gives {}."""
    result = updater(buffer.sample().to(device), counts.updates)
    if result is None:
        counts.skipped_updates += 1
        return {}
    counts.updates += 1
    return result
