"""One builder per concern of the DDPG / TD3 agent; each takes its own config node, no side
effects."""

from __future__ import annotations

import math
from collections.abc import Sequence

import torch
from tensordict.nn import TensorDictModule, TensorDictSequential
from torch import nn
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer
from torchrl.data.replay_buffers import RandomSampler
from torchrl.envs import EnvBase
from torchrl.modules import OrnsteinUhlenbeckProcessModule, ValueOperator
from torchrl.objectives import DDPGLoss, SoftUpdate, TD3Loss, ValueEstimators

from rlsmc.agent.config import (
    ACTOR,
    LOSS,
    BufferConfig,
    CriticConfig,
    ExplorationConfig,
    OptimConfig,
)
from rlsmc.agent.networks import MLPActor, SMCActor, SMCAffineActor, TwoBranchCritic
from rlsmc.agent.target import ForeachSoftUpdate
from rlsmc.runtime.errors import ConfigError
from rlsmc.runtime.validate import check_node
from rlsmc.sim.observation import observation_layout


def _obs_dim(env: EnvBase) -> int:
    return env.observation_spec["observation"].shape[-1]


def _act_dim(env: EnvBase) -> int:
    return env.action_spec.shape[-1]


def feature_columns(features: Sequence[str], order: int, chosen: Sequence[str]) -> list[int]:
    """The observation columns of the features `chosen` (of `features`), in observation order."""
    columns, start = [], 0
    for feat in features:
        width = len(observation_layout([feat], order))
        if feat in chosen:
            columns += range(start, start + width)
        start += width
    return columns


def _require(features: Sequence[str], needed: Sequence[str], where: str, why: str) -> None:
    missing = [f for f in needed if f not in features]
    if missing:
        raise ConfigError(f"{where}: env.features={list(features)} lacks {missing[0]!r} ({why})")


def make_actor(
    cfg, env: EnvBase, surface: Sequence[float], features: Sequence[str]
) -> TensorDictModule:
    """The deterministic actor observation -> action (u1); input width from the env's spec."""
    check_node(cfg, ACTOR, "actor")
    hidden, linear = list(cfg.hidden), cfg.linear
    if cfg.name == "mlp":
        net: nn.Module = MLPActor(_obs_dim(env), hidden, linear)
    else:
        _require(features, ["e"], f"actor.name={cfg.name}", "the SMC head's σ = Σ a_i e_i")
        order = len(surface)
        e_index = feature_columns(features, order, ["e"])
        if cfg.name == "smc_affine":
            _require(features, ["u_hat"], "actor.name=smc_affine", "r = r0 + ρ·û reads û")
            _require(features, list(cfg.inputs), f"actor.inputs={list(cfg.inputs)}", "trunk")
            net = SMCAffineActor(
                _obs_dim(env),
                e_index,
                feature_columns(features, order, ["u_hat"]),
                feature_columns(features, order, list(cfg.inputs)),
                surface,
                hidden,
                linear,
                cfg.squash,
                float(cfg.mu_scale),
                float(cfg.gain_scale),
            )
        else:
            trunk_index = None
            if cfg.get("inputs") is not None:
                _require(features, list(cfg.inputs), f"actor.inputs={list(cfg.inputs)}", "trunk")
                trunk_index = feature_columns(features, order, list(cfg.inputs))
            net = SMCActor(
                _obs_dim(env),
                e_index,
                surface,
                hidden,
                linear,
                cfg.squash,
                float(cfg.mu_scale),
                trunk_index=trunk_index,
            )
    return TensorDictModule(net, in_keys=["observation"], out_keys=["action"])


def make_critic(cfg, env: EnvBase, features: Sequence[str] = (), order: int = 0) -> ValueOperator:
    """Q(observation, action); `critic.inputs` (features of `features`, the env's, with the
    plant's order `order`) selects the columns it reads."""
    check_node(cfg, CriticConfig, "critic")
    obs_index = None
    if cfg.get("inputs") is not None:
        _require(features, list(cfg.inputs), f"critic.inputs={list(cfg.inputs)}", "critic")
        obs_index = feature_columns(features, order, list(cfg.inputs))
    net = TwoBranchCritic(
        _obs_dim(env),
        _act_dim(env),
        list(cfg.obs_hidden),
        list(cfg.action_hidden),
        list(cfg.joint_hidden),
        obs_index,
    )
    return ValueOperator(net, in_keys=["observation", "action"])


def make_exploration(cfg, actor: TensorDictModule, env: EnvBase) -> TensorDictSequential:
    """The actor followed by Ornstein-Uhlenbeck noise on its action (collection policy)."""
    check_node(cfg, ExplorationConfig, "exploration")
    ou = OrnsteinUhlenbeckProcessModule(
        spec=env.action_spec,
        sigma=float(cfg.sigma),
        theta=float(cfg.theta),
        dt=float(cfg.dt),
        eps_init=float(cfg.eps_init),
        eps_end=float(cfg.eps_end),
        annealing_num_steps=int(cfg.annealing_steps),
    )
    return TensorDictSequential(actor, ou)


def make_loss(cfg, actor: TensorDictModule, critic: ValueOperator) -> DDPGLoss | TD3Loss:
    """DDPGLoss, or TD3Loss with `num_qvalue_nets` independently initialised copies of the
    critic, both with target actor and critics and a TD(0) estimator with discount gamma."""
    check_node(cfg, LOSS, "loss")
    if cfg.name == "td3":
        # u1 is unbounded (the env's action spec), so the smoothed target action is not clipped.
        loss = TD3Loss(
            actor,
            critic,
            bounds=(-math.inf, math.inf),
            num_qvalue_nets=cfg.num_qvalue_nets,
            policy_noise=float(cfg.policy_noise),
            noise_clip=float(cfg.noise_clip),
            loss_function=cfg.loss_function,
            delay_actor=True,
            delay_qvalue=True,
        )
    else:
        loss = DDPGLoss(
            actor, critic, loss_function=cfg.loss_function, delay_actor=True, delay_value=True
        )
    loss.make_value_estimator(ValueEstimators.TD0, gamma=float(cfg.gamma))
    if not cfg.bootstrap_on_truncation:
        # A horizon truncation then stops bootstrapping like a termination does.
        loss.set_keys(terminated="done")
    return loss


def make_buffer(cfg, generator: torch.Generator | None = None) -> TensorDictReplayBuffer:
    check_node(cfg, BufferConfig, "buffer")
    return TensorDictReplayBuffer(
        storage=LazyTensorStorage(cfg.capacity),
        sampler=RandomSampler(),
        batch_size=cfg.batch_size,
        generator=generator,
    )


def update_schedule(cfg) -> tuple[str, int]:
    """(the critic's loss key in the loss output, critic updates per actor update)."""
    if cfg.name != "td3":
        return "loss_value", 1
    check_node(cfg, LOSS, "loss")
    return "loss_qvalue", cfg.policy_delay


def critic_params(loss: DDPGLoss | TD3Loss) -> list[torch.Tensor]:
    """The trained critic parameters (TD3: every copy of the twin critics)."""
    params = loss.qvalue_network_params if isinstance(loss, TD3Loss) else loss.value_network_params
    return list(params.values(True, True))


def make_optimizers(cfg, loss: DDPGLoss | TD3Loss) -> tuple[torch.optim.Adam, torch.optim.Adam]:
    """Adam for the actor (alpha_a) and the critic (alpha_c); optim.fused: one fused kernel per
    step (docs/bench: same update rule, different rounding order than the per-tensor loop)."""
    check_node(cfg, OptimConfig, "optim")
    kw = {"weight_decay": float(cfg.weight_decay), "fused": bool(cfg.fused)}
    actor = torch.optim.Adam(
        list(loss.actor_network_params.values(True, True)), lr=float(cfg.actor_lr), **kw
    )
    critic = torch.optim.Adam(critic_params(loss), lr=float(cfg.critic_lr), **kw)
    return actor, critic


def make_target_updater(cfg, loss: DDPGLoss | TD3Loss) -> SoftUpdate:
    check_node(cfg, OptimConfig, "optim")
    return ForeachSoftUpdate(loss, tau=float(cfg.tau))
