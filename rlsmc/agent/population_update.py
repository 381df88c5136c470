"""The DDPG / TD3 update of a population: K agents' losses from one batched forward, summed, so
that each agent's gradient is its own loss's alone and the per-agent Adam steps it as if alone.

TorchRL's DDPGLoss runs its networks through TensorDict parameter swaps (`to_module`) that know
no population dimension, so the loss is written out here, the same math as
`DDPGLoss(actor, critic, delay_actor=True, delay_value=True)` with
`make_value_estimator(ValueEstimators.TD0, gamma)` and mean reduction, per agent k:

    loss_value_k = mean_i distance(Q_k(s_i, a_i), r_i + γ_k · (1 − term_i) · Q'_k(s'_i, μ'_k(s'_i)))
    loss_actor_k = mean_i −Q_k(s_i, μ_k(s_i))       (critic parameters detached)

with the target networks Q', μ' moved by the soft update after each step
(tests/test_population.py: agent k against its single run, ≤ 1e-5 after 50 updates).

TD3 (`smoothing` given; the same math as rlsmc.agent.components.make_loss's TD3Loss with mean
reduction): the critic is agent k's nq copies (population_td3.TwinCritics), and

    y_i = r_i + γ_k · (1 − term_i) · min_j Q'_{k,j}(s'_i, μ'_k(s'_i) + clip(σ·ε_i, ±c))
    loss_value_k = mean_i Σ_j distance(Q_{k,j}(s_i, a_i), y_i)
    loss_actor_k = mean_i −Q_{k,1}(s_i, μ_k(s_i))   (only every policy_delay-th update of agent
                                                     k, with its soft target updates)
"""

from __future__ import annotations

import copy

import torch
from torch import Tensor, nn
from torch.func import functional_call
from torchrl.objectives.utils import distance_loss

from rlsmc.agent.population_optim import FlatParams, PopulationAdam, clip_per_agent, soft_update
from rlsmc.agent.population_td3 import TargetSmoothing


def _frozen_copy(net: nn.Module) -> nn.Module:
    target = copy.deepcopy(net)
    for p in target.parameters():
        p.requires_grad_(False)
    return target


class PopulationUpdater:
    """Per agent: a DDPG or TD3 update (critic, actor, soft target update) of the agents in
    `mask`; `critic` is the stacked critic, or a TwinCritics (its `copies` per agent) with TD3's
    `smoothing` and `policy_delay`."""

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
        policy_delay: int = 1,
        smoothing: TargetSmoothing | None = None,
    ) -> None:
        self.actor, self.critic = actor, critic
        self.smoothing, self.policy_delay = smoothing, int(policy_delay)
        self.loss_function, self.terminated_key = loss_function, terminated_key
        self.grad_clip = None if grad_clip is None else float(grad_clip)
        copies = getattr(critic, "copies", 1)  # TwinCritics: one Adam row per agent's copies
        self.flat_actor, self.flat_critic = FlatParams([actor]), FlatParams([critic], copies)
        # The targets start as copies of the networks (DDPGLoss's delayed parameters).
        self.target_actor, self.target_critic = _frozen_copy(actor), _frozen_copy(critic)
        self.flat_target_actor = FlatParams([self.target_actor])
        self.flat_target_critic = FlatParams([self.target_critic], copies)
        device, dtype = self.flat_actor.flat.device, self.flat_actor.flat.dtype
        self.gamma = torch.tensor(gamma, dtype=dtype, device=device).view(-1, 1, 1)
        self.tau = torch.tensor(tau, dtype=dtype, device=device)
        self.opt_actor = PopulationAdam(self.flat_actor, actor_lr, weight_decay, fused)
        self.opt_critic = PopulationAdam(self.flat_critic, critic_lr, weight_decay, fused)

    def losses(
        self, batch: dict[str, Tensor], moving: list[bool], with_actor: bool = True
    ) -> tuple[Tensor | None, Tensor]:
        """(loss_actor [K], loss_value [K]) of a batch of [K, N, …] tensors; `moving`: the
        agents that update (TD3: the ones that draw their smoothing noise); loss_actor None
        without `with_actor` (no agent's actor moves at this update)."""
        obs, action = batch["observation"], batch["action"]
        pred = self.critic(obs, action).squeeze(-1)  # [K, N] (TD3: [K, nq, N])
        with torch.no_grad():
            next_obs = batch["next_observation"]
            next_action = self.target_actor(next_obs)
            if self.smoothing is not None:
                next_action = next_action + self.smoothing(next_action, moving)
            next_value = self.target_critic(next_obs, next_action)
            if self.smoothing is not None:
                next_value = next_value.min(1).values  # the smaller of the twin targets
            not_terminated = (~batch[self.terminated_key]).int()
            target = (batch["reward"] + self.gamma * not_terminated * next_value).squeeze(-1)
        if self.smoothing is None:
            loss_value = distance_loss(pred, target, loss_function=self.loss_function).mean(-1)
        else:
            target = target.unsqueeze(1).expand_as(pred)
            loss_value = distance_loss(pred, target, loss_function=self.loss_function)
            loss_value = loss_value.sum(1).mean(-1)
        if not with_actor:
            return None, loss_value
        if self.smoothing is None:
            detached = {name: p.detach() for name, p in self.critic.named_parameters()}
            q = functional_call(self.critic, detached, (obs, self.actor(obs)))
        else:
            q = self.critic.first(obs, self.actor(obs))
        return (-q.squeeze(-1)).mean(-1), loss_value

    def __call__(
        self, batch: dict[str, Tensor], mask: Tensor, updates_done: list[int]
    ) -> tuple[Tensor, Tensor, Tensor, Tensor]:
        """Update the agents in `mask` [K] from `batch`, agent k's `updates_done[k]`-th update;
        (loss_actor, loss_value, updated, with_actor): an agent whose loss is not finite changes
        nothing (a single run's skipped update); with_actor: the agents whose actor and targets
        moved (every agent at DDPG's policy delay 1); loss_actor is NaN where no actor loss was
        computed (no agent's actor moved at this update)."""
        moving = mask.tolist()
        with_actor = mask & torch.tensor(
            [n % self.policy_delay == 0 for n in updates_done], device=mask.device
        )
        loss_actor, loss_value = self.losses(batch, moving, bool(with_actor.any()))
        if loss_actor is None:
            loss_actor = torch.full_like(loss_value, float("nan"))
            total = loss_value
        else:
            total = loss_value + torch.where(with_actor, loss_actor, torch.zeros_like(loss_actor))
        updated = mask & torch.isfinite(total)
        with_actor = with_actor & updated
        self.flat_actor.zero_grad()
        self.flat_critic.zero_grad()
        torch.where(updated, total, torch.zeros_like(total)).sum().backward()
        steps = (
            (self.flat_critic, self.opt_critic, updated),
            (self.flat_actor, self.opt_actor, with_actor),
        )
        for flat, opt, moved in steps:
            grad = clip_per_agent(flat.grad(), self.grad_clip)
            opt.step(grad, moved.tolist())
        with torch.no_grad():
            soft_update(self.flat_target_actor, self.flat_actor, self.tau, with_actor)
            soft_update(self.flat_target_critic, self.flat_critic, self.tau, with_actor)
        return loss_actor.detach(), loss_value.detach(), updated, with_actor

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
