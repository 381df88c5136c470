"""The pipeline's agent as the trainer builds it (same factory, same Updater, the same replay
update), on a buffer filled by real env steps, for the update benchmarks; and the composed
configs they run on."""

from __future__ import annotations

import dataclasses

import torch
from hydra import compose, initialize_config_dir
from omegaconf import DictConfig, open_dict
from torchrl.envs import InitTracker, TransformedEnv
from torchrl.envs.utils import ExplorationType, set_exploration_type

from benchmarks import ROOT
from rlsmc.agent.factory import STORED_KEYS, Agent, build_agent
from rlsmc.agent.update import replay_update
from rlsmc.config.schema import validate_config
from rlsmc.sim.physics import make_loop, make_physics
from rlsmc.training.env import make_env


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
class BenchAgent(Agent):
    """The factory's Agent (rlsmc.agent.factory) with its config, env and update counts."""

    cfg: DictConfig | None = None
    env: TransformedEnv | None = None
    updates: int = 0
    skipped_updates: int = 0

    def update(self) -> dict[str, float]:
        """One update as the trainer runs it: rlsmc.agent.update.replay_update (sample, the
        Updater, a skipped update counted in skipped_updates; {} back then)."""
        return replay_update(self.updater, self.buffer, self)


def make_agent(cfg: DictConfig, fill: int = 700, target_updater=None) -> BenchAgent:
    """Build the agent with train's build_agent and fill its buffer with `fill` transitions of
    the exploring policy (env copies batched to fill quickly; the transitions are the same
    kind). `target_updater(loss)` replaces the configured one (the benchmark's "before")."""
    torch.manual_seed(int(cfg.seed))
    physics = make_physics(cfg)
    loop = make_loop(cfg, physics)
    with open_dict(cfg):
        cfg.env.batch_size = 70
    env = TransformedEnv(make_env(cfg.env, loop), InitTracker())
    env.set_seed(int(cfg.seed))
    built = build_agent(cfg, env, physics, target_updater=target_updater)
    buffer = built.buffer
    td = env.reset()
    while len(buffer) < fill:
        with torch.no_grad(), set_exploration_type(ExplorationType.RANDOM):
            td = built.explore(td)
        step_td, td = env.step_and_maybe_reset(td)
        buffer.extend(step_td.select(*STORED_KEYS))
    parts = {f.name: getattr(built, f.name) for f in dataclasses.fields(built)}
    return BenchAgent(**parts, cfg=cfg, env=env)
