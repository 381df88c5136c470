"""The pipeline's agent as train.py builds it (same builders, same Updater), on a buffer filled
by real env steps, for the update benchmark."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import torch
from hydra import compose, initialize_config_dir
from omegaconf import DictConfig, open_dict
from torchrl.envs import InitTracker, TransformedEnv
from torchrl.envs.utils import ExplorationType, set_exploration_type

from rlsmc.agent.builders import (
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
from rlsmc.build import make_loop, make_physics
from rlsmc.env import make_env
from rlsmc.schema import validate_config
from rlsmc.train import STORED_KEYS

ROOT = Path(__file__).resolve().parents[2]


def paper_config(overrides: list[str] = (), exp: str = "paper") -> DictConfig:
    """The composed `+exp=<exp>` config with `overrides` (validated like train's)."""
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        cfg = compose("train", overrides=[f"+exp={exp}", *overrides])
    with open_dict(cfg):
        cfg.paths.output_dir = "/unused"
    validate_config(cfg)
    return cfg


def width(w: int) -> list[str]:
    """Overrides setting every hidden layer of actor and critic to width w."""
    return [
        f"actor.hidden=[{w},{w},{w}]",
        f"critic.obs_hidden=[{w},{w},{w}]",
        f"critic.action_hidden=[{w},{w},{w}]",
        f"critic.joint_hidden=[{w},{w}]",
    ]


@dataclasses.dataclass
class Agent:
    cfg: DictConfig
    env: TransformedEnv
    actor: torch.nn.Module
    critic: torch.nn.Module
    loss: torch.nn.Module
    buffer: object
    updater: Updater
    updates: int = 0

    def update(self) -> dict | None:
        """Exactly train.py's update(): sample, then the Updater."""
        out = self.updater(self.buffer.sample(), self.updates)
        self.updates += 1
        return out


def make_agent(cfg: DictConfig, fill: int = 700, target_updater=None) -> Agent:
    """Build the agent like rlsmc.train.train and fill its buffer with `fill` transitions of
    the exploring policy (env copies batched to fill quickly; the transitions are the same
    kind). `target_updater(loss)` replaces the configured one (the benchmark's "before")."""
    torch.manual_seed(int(cfg.seed))
    physics = make_physics(cfg)
    loop = make_loop(cfg, physics)
    with open_dict(cfg):
        cfg.env.batch_size = 70
    env = TransformedEnv(make_env(cfg.env, loop), InitTracker())
    env.set_seed(int(cfg.seed))
    actor = make_actor(cfg.actor, env, physics.smc.a.tolist(), list(cfg.env.features))
    critic = make_critic(cfg.critic, env)
    explore = make_exploration(cfg.exploration, actor, env)
    loss = make_loss(cfg.loss, actor, critic)
    buffer = make_buffer(cfg.buffer, torch.Generator().manual_seed(int(cfg.seed)))
    opt_actor, opt_critic = make_optimizers(cfg.optim, loss)
    target = (
        make_target_updater(cfg.optim, loss) if target_updater is None else target_updater(loss)
    )
    td = env.reset()
    while len(buffer) < fill:
        with torch.no_grad(), set_exploration_type(ExplorationType.RANDOM):
            td = explore(td)
        step_td, td = env.step_and_maybe_reset(td)
        buffer.extend(step_td.select(*STORED_KEYS))
    updater = Updater(
        loss,
        opt_actor,
        opt_critic,
        target,
        *update_schedule(cfg.loss),
        cfg.optim.grad_clip,
        bool(cfg.optim.bf16_autocast),
    )
    return Agent(cfg, env, actor, critic, loss, buffer, updater)
