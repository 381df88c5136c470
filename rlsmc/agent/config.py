"""The agent's config nodes (conf/actor, critic, exploration, loss, buffer, optim), each key
declared once with its type and rule (rlsmc/runtime/keys.py); the builders are in
rlsmc/agent/components.py. The actor and loss groups are one registry each: name -> node."""

from __future__ import annotations

from rlsmc.runtime.keys import Options, each, ge, ge_key, gt, key, lt, node, one_of, within
from rlsmc.sim.observation import FEATURES

SQUASHES = ("tanh", "sigmoid")
LOSS_FUNCTIONS = ("l2", "l1", "smooth_l1")  # torchrl's distance_loss
TRUNK_FEATURES = tuple(f for f in FEATURES if f != "u_hat")  # what smc_affine's trunk may read


@node
class MLPActorConfig:
    """actor=mlp: a plain MLP trunk whose last layer outputs u1."""

    name: str
    hidden: list[int] = key(each(ge(1)))
    linear: int = key(ge(1))


@node
class SMCHeadActorConfig(MLPActorConfig):
    """actor=smc_head (paper Fig. 1): the trunk, then u1 = -r - mu*sign(sigma); the trunk
    reads the features `inputs` of env.features (null: the whole observation)."""

    squash: str = key(one_of(SQUASHES))
    mu_scale: float = key(gt(0))
    inputs: list[str] | None = key(each(one_of(FEATURES)), default=None)


@node
class SMCAffineActorConfig(SMCHeadActorConfig):
    """actor=smc_affine: the SMC head with r = r0 + ρ·û, ρ = gain_scale·tanh(ρ_raw); the trunk
    reads the features `inputs` (env.features must hold them, 'e' and 'u_hat')."""

    gain_scale: float = key(gt(0))
    inputs: list[str] = key(each(one_of(TRUNK_FEATURES)))


ACTORS = {
    "smc_head": SMCHeadActorConfig,
    "smc_affine": SMCAffineActorConfig,
    "mlp": MLPActorConfig,
}
ACTOR = Options(ACTORS)


@node
class CriticConfig:
    """`inputs`: the features of env.features the critic reads (null: the whole observation)."""

    inputs: list[str] | None = key(each(one_of(FEATURES)), default=None)
    obs_hidden: list[int] = key(each(ge(1)))
    action_hidden: list[int] = key(each(ge(1)))
    joint_hidden: list[int] = key(each(ge(1)))


@node
class ExplorationConfig:
    sigma: float = key(ge(0))
    theta: float = key(ge(0))
    dt: float = key(ge(0))
    eps_init: float
    eps_end: float
    annealing_steps: int = key(ge(1))


@node
class DDPGLossConfig:
    name: str
    gamma: float = key(within(0, 1))
    loss_function: str = key(one_of(LOSS_FUNCTIONS))
    bootstrap_on_truncation: bool


@node
class TD3LossConfig(DDPGLossConfig):
    num_qvalue_nets: int = key(ge(2))
    policy_delay: int = key(ge(1))
    policy_noise: float = key(ge(0))
    noise_clip: float = key(ge(0))


LOSSES = {"ddpg": DDPGLossConfig, "td3": TD3LossConfig}
LOSS = Options(LOSSES)


@node
class BufferConfig:
    capacity: int = key(ge_key("buffer.batch_size"))
    batch_size: int = key(ge(1))


@node
class OptimConfig:
    actor_lr: float = key(gt(0))
    critic_lr: float = key(gt(0))
    tau: float = key(within(0, 1))
    weight_decay: float = key(ge(0))
    grad_clip: float | None = key(gt(0))
    fused: bool
    bf16_autocast: bool
    # linear decay of both rates to lr_decay_to x after lr_decay_from x trainer.episodes
    lr_decay_to: float = key(within(0, 1), default=1.0)
    lr_decay_from: float = key(ge(0), lt(1), default=0.5)
