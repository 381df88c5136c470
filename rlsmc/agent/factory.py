"""The whole learning agent from the config: actor, critic, exploration, loss, replay buffer,
optimisers, target updater and Updater — the one assembly that rlsmc.training.trainer and the
benchmarks share."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import torch
from omegaconf import DictConfig
from tensordict.nn import TensorDictModule, TensorDictSequential
from torchrl.envs import EnvBase
from torchrl.objectives import SoftUpdate

from rlsmc.agent.components import (
    make_actor,
    make_buffer,
    make_critic,
    make_exploration,
    make_loss,
    make_optimizers,
    make_target_updater,
    update_schedule,
)
from rlsmc.agent.update import Updater
from rlsmc.sim.physics import Physics

# What one transition in the replay buffer holds.
STORED_KEYS = (
    "observation",
    "action",
    ("next", "observation"),
    ("next", "reward"),
    ("next", "done"),
    ("next", "terminated"),
    ("next", "truncated"),
)


@dataclasses.dataclass
class Agent:
    actor: TensorDictModule
    critic: torch.nn.Module
    explore: TensorDictSequential  # actor + OU noise, the collecting policy
    loss: torch.nn.Module
    buffer: object
    generator: torch.Generator  # the buffer's sampling generator (checkpointed)
    opt_actor: torch.optim.Optimizer
    opt_critic: torch.optim.Optimizer
    updater: Updater


def build_agent(
    cfg: DictConfig,
    env: EnvBase,
    physics: Physics,
    device: torch.device | str = "cpu",
    target_updater: Callable[[torch.nn.Module], SoftUpdate] | None = None,
) -> Agent:
    """The agent for `env` (shapes from its specs; the actor's SMC head on the surface of
    `physics`). Parameters are drawn from torch's global generator in a fixed order (actor,
    critic, exploration, loss), so seeding torch first makes the build deterministic.
    `target_updater(loss)` replaces the configured soft update (the benchmark's baseline)."""
    surface = physics.smc.a.tolist()
    actor = make_actor(cfg.actor, env, surface, list(cfg.env.features)).to(device)
    critic = make_critic(cfg.critic, env, list(cfg.env.features), len(surface)).to(device)
    explore = make_exploration(cfg.exploration, actor, env).to(device)
    loss = make_loss(cfg.loss, actor, critic)
    generator = torch.Generator().manual_seed(int(cfg.seed))
    buffer = make_buffer(cfg.buffer, generator)
    opt_actor, opt_critic = make_optimizers(cfg.optim, loss)
    target = (target_updater or (lambda lo: make_target_updater(cfg.optim, lo)))(loss)
    updater = Updater(
        loss,
        opt_actor,
        opt_critic,
        target,
        *update_schedule(cfg.loss),
        cfg.optim.grad_clip,
        bool(cfg.optim.bf16_autocast),
    )
    return Agent(actor, critic, explore, loss, buffer, generator, opt_actor, opt_critic, updater)
