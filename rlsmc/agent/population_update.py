"""The DDPG update of a population: K agents' losses from one batched forward, summed, so that
each agent's gradient is its own loss's alone and the per-agent Adam steps it as if alone.

TorchRL's DDPGLoss runs its networks through TensorDict parameter swaps (`to_module`) that know
no population dimension, so the loss is written out here, the same math as
`DDPGLoss(actor, critic, delay_actor=True, delay_value=True)` with
`make_value_estimator(ValueEstimators.TD0, gamma)` and mean reduction, per agent k:

    loss_value_k = mean_i distance(Q_k(s_i, a_i), r_i + γ_k · (1 − term_i) · Q'_k(s'_i, μ'_k(s'_i)))
    loss_actor_k = mean_i −Q_k(s_i, μ_k(s_i))       (critic parameters detached)

with the target networks Q', μ' moved by the soft update after each step
(tests/test_population.py: agent k against its single run, ≤ 1e-5 after 50 updates).
"""

from __future__ import annotations

import copy

import torch
from torch import Tensor, nn
from torch.func import functional_call
from torchrl.objectives.utils import distance_loss

from rlsmc.agent.population_optim import FlatParams, PopulationAdam, clip_per_agent, soft_update


def _frozen_copy(net: nn.Module) -> nn.Module:
    target = copy.deepcopy(net)
    for p in target.parameters():
        p.requires_grad_(False)
    return target


class PopulationUpdater:
    """Per agent: a DDPG update (critic, actor, soft target update) of the agents in `mask`."""

    def __init__(
        self,
        actor: nn.Module,
        critic: nn.Module,
        gamma: list[float],
        loss_function: str,
        terminated_key: str,
        actor_lr: list[float],
        critic_lr: list[float],
        tau: list[float],
        weight_decay: float,
        grad_clip: float | None,
        fused: bool = False,
    ) -> None:
        self.actor, self.critic = actor, critic
        self.loss_function, self.terminated_key = loss_function, terminated_key
        self.grad_clip = None if grad_clip is None else float(grad_clip)
        self.flat_actor, self.flat_critic = FlatParams([actor]), FlatParams([critic])
        # The targets start as copies of the networks (DDPGLoss's delayed parameters).
        self.target_actor, self.target_critic = _frozen_copy(actor), _frozen_copy(critic)
        self.flat_target_actor = FlatParams([self.target_actor])
        self.flat_target_critic = FlatParams([self.target_critic])
        device, dtype = self.flat_actor.flat.device, self.flat_actor.flat.dtype
        self.gamma = torch.tensor(gamma, dtype=dtype, device=device).view(-1, 1, 1)
        self.tau = torch.tensor(tau, dtype=dtype, device=device)
        self.opt_actor = PopulationAdam(self.flat_actor, actor_lr, weight_decay, fused)
        self.opt_critic = PopulationAdam(self.flat_critic, critic_lr, weight_decay, fused)

    def losses(self, batch: dict[str, Tensor]) -> tuple[Tensor, Tensor]:
        """(loss_actor [K], loss_value [K]) of a batch of [K, N, …] tensors."""
        obs, action = batch["observation"], batch["action"]
        pred = self.critic(obs, action).squeeze(-1)
        with torch.no_grad():
            next_obs = batch["next_observation"]
            next_value = self.target_critic(next_obs, self.target_actor(next_obs))
            not_terminated = (~batch[self.terminated_key]).int()
            target = (batch["reward"] + self.gamma * not_terminated * next_value).squeeze(-1)
        loss_value = distance_loss(pred, target, loss_function=self.loss_function).mean(-1)
        detached = {name: p.detach() for name, p in self.critic.named_parameters()}
        q = functional_call(self.critic, detached, (obs, self.actor(obs)))
        loss_actor = (-q.squeeze(-1)).mean(-1)
        return loss_actor, loss_value

    def __call__(self, batch: dict[str, Tensor], mask: Tensor) -> tuple[Tensor, Tensor, Tensor]:
        """Update the agents in `mask` [K] from `batch`; (loss_actor, loss_value, updated): an
        agent whose loss is not finite changes nothing (a single run's skipped update)."""
        loss_actor, loss_value = self.losses(batch)
        total = loss_actor + loss_value
        updated = mask & torch.isfinite(total)
        self.flat_actor.zero_grad()
        self.flat_critic.zero_grad()
        torch.where(updated, total, torch.zeros_like(total)).sum().backward()
        moving = updated.tolist()
        for flat, opt in ((self.flat_critic, self.opt_critic), (self.flat_actor, self.opt_actor)):
            grad = clip_per_agent(flat.grad(), self.grad_clip)
            opt.step(grad, moving)
        with torch.no_grad():
            soft_update(self.flat_target_actor, self.flat_actor, self.tau, updated)
            soft_update(self.flat_target_critic, self.flat_critic, self.tau, updated)
        return loss_actor.detach(), loss_value.detach(), updated

    def state_dict(self) -> dict:
        return {
            "actor": self.flat_actor.flat,
            "critic": self.flat_critic.flat,
            "target_actor": self.flat_target_actor.flat,
            "target_critic": self.flat_target_critic.flat,
            "opt_actor": self.opt_actor.state_dict(),
            "opt_critic": self.opt_critic.state_dict(),
        }

    def load_state_dict(self, state: dict) -> None:
        with torch.no_grad():
            for name in ("actor", "critic", "target_actor", "target_critic"):
                getattr(self, f"flat_{name}").flat.copy_(state[name])
        self.opt_actor.load_state_dict(state["opt_actor"])
        self.opt_critic.load_state_dict(state["opt_critic"])
