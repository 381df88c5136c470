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

from rlsmc.agent.networks import MLPActor, SMCActor, TwoBranchCritic
from rlsmc.agent.target import ForeachSoftUpdate
from rlsmc.runtime.errors import ConfigError
from rlsmc.sim.observation import observation_layout

ACTORS = ("smc_head", "mlp")
SQUASHES = ("tanh", "sigmoid")
LOSS_FUNCTIONS = ("l2", "l1", "smooth_l1")  # torchrl's distance_loss
LOSSES = ("ddpg", "td3")


def _obs_dim(env: EnvBase) -> int:
    return env.observation_spec["observation"].shape[-1]


def _act_dim(env: EnvBase) -> int:
    return env.action_spec.shape[-1]


def _positive_ints(values: Sequence, where: str) -> list[int]:
    out = list(values)
    if any(not isinstance(v, int) or v < 1 for v in out):
        raise ConfigError(f"{where}={out}: every width must be an integer >= 1")
    return out


def make_actor(
    cfg, env: EnvBase, surface: Sequence[float], features: Sequence[str]
) -> TensorDictModule:
    """The deterministic actor observation -> action (u1); input width from the env's spec."""
    if cfg.name not in ACTORS:
        raise ConfigError(f"actor.name={cfg.name!r}: must be one of {', '.join(ACTORS)}")
    hidden = _positive_ints(cfg.hidden, "actor.hidden")
    (linear,) = _positive_ints([cfg.linear], "actor.linear")
    if cfg.name == "mlp":
        net: nn.Module = MLPActor(_obs_dim(env), hidden, linear)
    else:
        if cfg.squash not in SQUASHES:
            raise ConfigError(f"actor.squash={cfg.squash!r}: must be 'tanh' or 'sigmoid'")
        if not float(cfg.mu_scale) > 0:
            raise ConfigError(f"actor.mu_scale={cfg.mu_scale}: must be > 0")
        if "e" not in features:
            raise ConfigError(
                f"env.features={list(features)}: the SMC head needs 'e' (σ = Σ a_i e_i)"
            )
        layout = observation_layout(features, len(surface))
        e_index = [layout.index(f"e{i}") for i in range(1, len(surface) + 1)]
        net = SMCActor(
            _obs_dim(env), e_index, surface, hidden, linear, cfg.squash, float(cfg.mu_scale)
        )
    return TensorDictModule(net, in_keys=["observation"], out_keys=["action"])


def make_critic(cfg, env: EnvBase) -> ValueOperator:
    net = TwoBranchCritic(
        _obs_dim(env),
        _act_dim(env),
        _positive_ints(cfg.obs_hidden, "critic.obs_hidden"),
        _positive_ints(cfg.action_hidden, "critic.action_hidden"),
        _positive_ints(cfg.joint_hidden, "critic.joint_hidden"),
    )
    return ValueOperator(net, in_keys=["observation", "action"])


def make_exploration(cfg, actor: TensorDictModule, env: EnvBase) -> TensorDictSequential:
    """The actor followed by Ornstein-Uhlenbeck noise on its action (collection policy)."""
    for key in ("sigma", "theta", "dt"):
        if not float(cfg[key]) >= 0:
            raise ConfigError(f"exploration.{key}={cfg[key]}: must be >= 0")
    if not isinstance(cfg.annealing_steps, int) or cfg.annealing_steps < 1:
        raise ConfigError(
            f"exploration.annealing_steps={cfg.annealing_steps}: must be an integer >= 1"
        )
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
    if cfg.name not in LOSSES:
        raise ConfigError(f"loss.name={cfg.name!r}: must be one of {', '.join(LOSSES)}")
    if not 0 < float(cfg.gamma) <= 1:
        raise ConfigError(f"loss.gamma={cfg.gamma}: must be in (0, 1]")
    if cfg.loss_function not in LOSS_FUNCTIONS:
        raise ConfigError(
            f"loss.loss_function={cfg.loss_function!r}: must be one of {', '.join(LOSS_FUNCTIONS)}"
        )
    if cfg.name == "td3":
        update_schedule(cfg)  # validates policy_delay
        for key in ("policy_noise", "noise_clip"):
            if not float(cfg[key]) >= 0:
                raise ConfigError(f"loss.{key}={cfg[key]}: must be >= 0")
        if not isinstance(cfg.num_qvalue_nets, int) or cfg.num_qvalue_nets < 2:
            raise ConfigError(
                f"loss.num_qvalue_nets={cfg.num_qvalue_nets}: must be an integer >= 2"
            )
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
    if not isinstance(cfg.batch_size, int) or cfg.batch_size < 1:
        raise ConfigError(f"buffer.batch_size={cfg.batch_size}: must be an integer >= 1")
    if not isinstance(cfg.capacity, int) or cfg.capacity < cfg.batch_size:
        raise ConfigError(f"buffer.capacity={cfg.capacity}: must be an integer >= batch_size")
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
    if not isinstance(cfg.policy_delay, int) or cfg.policy_delay < 1:
        raise ConfigError(f"loss.policy_delay={cfg.policy_delay}: must be an integer >= 1")
    return "loss_qvalue", cfg.policy_delay


def critic_params(loss: DDPGLoss | TD3Loss) -> list[torch.Tensor]:
    """The trained critic parameters (TD3: every copy of the twin critics)."""
    params = loss.qvalue_network_params if isinstance(loss, TD3Loss) else loss.value_network_params
    return list(params.values(True, True))


def make_optimizers(cfg, loss: DDPGLoss | TD3Loss) -> tuple[torch.optim.Adam, torch.optim.Adam]:
    """Adam for the actor (alpha_a) and the critic (alpha_c); optim.fused: one fused kernel per
    step (docs/bench: same update rule, different rounding order than the per-tensor loop)."""
    for key in ("actor_lr", "critic_lr"):
        if not float(cfg[key]) > 0:
            raise ConfigError(f"optim.{key}={cfg[key]}: must be > 0")
    if not float(cfg.weight_decay) >= 0:
        raise ConfigError(f"optim.weight_decay={cfg.weight_decay}: must be >= 0")
    if cfg.grad_clip is not None and not float(cfg.grad_clip) > 0:
        raise ConfigError(f"optim.grad_clip={cfg.grad_clip}: must be > 0 or null")
    kw = {"weight_decay": float(cfg.weight_decay), "fused": bool(cfg.fused)}
    actor = torch.optim.Adam(
        list(loss.actor_network_params.values(True, True)), lr=float(cfg.actor_lr), **kw
    )
    critic = torch.optim.Adam(critic_params(loss), lr=float(cfg.critic_lr), **kw)
    return actor, critic


def make_target_updater(cfg, loss: DDPGLoss | TD3Loss) -> SoftUpdate:
    if not 0 < float(cfg.tau) <= 1:
        raise ConfigError(f"optim.tau={cfg.tau}: must be in (0, 1]")
    return ForeachSoftUpdate(loss, tau=float(cfg.tau))
