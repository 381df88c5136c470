"""scripts/train_peer.py's job: a Stable-Baselines3 peer (TD3 or SAC at SB3's defaults) trained on
the plant on the same footing as our agent (docs/baselines.md), written as a standard run dir.

Same footing: the gymnasium env (rlsmc/training/gym_env.py) runs THE transition of our TorchRL
env — the same observation (env.features), reward, bound, horizon, initial-state distribution and
per-episode truth and reference draws — and the sample budget is ours: peer.total_timesteps =
null means trainer.episodes × env.horizon env samples, what our trainer collects (its episodes
are counted over all env.batch_size copies; here the copies are one batched VecEnv over our
TorchRL env, rlsmc/training/gym_vec_env.py, or with peer.vec_env=dummy a DummyVecEnv). SB3 needs a
bounded action: u1 ∈ [−peer.action_bound, peer.action_bound]. The periodic and final
deterministic evaluations, episodes_to_threshold, trainer.keep (on the training start, or on
trainer.selection_suite), the report suites and the exported policy are the trainer's
(rlsmc/training/trainer.py), so report.py, figures and scripts/evaluate.py controller=policy
read a peer's run dir like any of ours.

Checkpoints (trainer.checkpoint_every > 0; peer.vec_env=batched): SB3 learns in chunks of
trainer.checkpoint_every × env.horizon env samples (that many episodes while none diverges),
rounded up to whole vector steps, and the run's state is written between two chunks
(rlsmc/training/peer_checkpoint.py); trainer.resume=<run dir> continues from it bit for bit, into
that dir, as our trainer does. SB3's `learn(reset_num_timesteps=False)` in chunks is its single
`learn` cut at step boundaries: nothing of a step is left half done, the env is not reset, and
its learning rate is a number from the config (constant: the one schedule that would read the
chunk's end).
"""

from __future__ import annotations

import copy
import time
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf

from rlsmc.config.schema import TRAIN, TrainConfig, validate_config
from rlsmc.evaluation.policy_io import save_policy
from rlsmc.evaluation.rollout import make_tolerances, rollout_starts, zero_policy
from rlsmc.runtime.errors import ConfigError
from rlsmc.runtime.hparams import hparam_metrics, run_hparams
from rlsmc.runtime.io import write_json
from rlsmc.runtime.keys import ge, gt, key, node, one_of
from rlsmc.runtime.logger import Logger
from rlsmc.runtime.machine import machine_info
from rlsmc.runtime.provenance import job_overrides, package_version
from rlsmc.sim.observation import observation_layout
from rlsmc.sim.physics import make_loop, make_physics
from rlsmc.training.checkpoint import check_resumable, record_budget
from rlsmc.training.peer_actor import peer_actor
from rlsmc.training.peer_checkpoint import (
    load_peer_checkpoint,
    peer_state,
    restore_peer,
    save_peer_checkpoint,
)

# The trainer's evaluation, so a peer's final.<start> are computed exactly as ours.
from rlsmc.training.periodic_eval import eval_starts as named_starts
from rlsmc.training.periodic_eval import evaluate_policy
from rlsmc.training.progress import Counters
from rlsmc.training.selection import Selection

ALGOS = ("td3", "sac")
VEC_ENVS = ("batched", "dummy")  # one batched env of B copies | SB3's DummyVecEnv of B PlantGyms


@node
class PeerConfig:
    """conf/train_peer.yaml's `peer` node (docs/baselines.md)."""

    algo: str = key(one_of(ALGOS))
    total_timesteps: int | None = key(ge(1))
    action_bound: float = key(gt(0))
    action_noise_std: float | None = key(ge(0))
    vec_env: str = key(one_of(VEC_ENVS))
    kwargs: dict[str, Any]  # SB3 constructor keyword arguments


@node
class TrainPeerConfig(TrainConfig):
    """conf/train_peer.yaml: the training config plus the peer node."""

    entry: ClassVar[str] = TRAIN

    peer: PeerConfig


# SB3 hyper-parameters recorded in metrics.json (the defaults actually used).
RECORDED = ("learning_rate", "buffer_size", "learning_starts", "batch_size", "tau", "gamma")
RECORDED += ("train_freq", "gradient_steps", "policy_delay", "target_policy_noise")
RECORDED += ("target_noise_clip", "ent_coef", "target_entropy", "target_update_interval")


def sample_budget(cfg: DictConfig) -> int:
    """peer.total_timesteps, or ours: trainer.episodes × env.horizon (the trainer counts the
    episodes of all env copies together)."""
    if cfg.peer.total_timesteps is not None:
        return int(cfg.peer.total_timesteps)
    return int(cfg.trainer.episodes) * int(cfg.env.horizon)


def _check(cfg: DictConfig) -> None:
    validate_config(cfg, TrainPeerConfig)
    if cfg.trainer.episodes < 1:
        raise ConfigError(f"trainer.episodes={cfg.trainer.episodes}: must be an integer >= 1")
    if cfg.trainer.eval_every < 0:
        raise ConfigError(f"trainer.eval_every={cfg.trainer.eval_every}: must be an integer >= 0")
    if cfg.trainer.keep not in ("last", "best"):
        raise ConfigError(f"trainer.keep={cfg.trainer.keep!r}: must be 'last' or 'best'")
    checkpoints = cfg.trainer.checkpoint_every or cfg.trainer.resume is not None
    if checkpoints and cfg.peer.vec_env != "batched":
        raise ConfigError(
            f"peer.vec_env={cfg.peer.vec_env}: a peer run checkpoints and resumes with the batched"
            " env only (or set trainer.checkpoint_every=0)"
        )
    if not cfg.peer.action_bound > 0:
        raise ConfigError(f"peer.action_bound={cfg.peer.action_bound}: must be > 0")
    if cfg.peer.total_timesteps is not None and cfg.peer.total_timesteps < 1:
        raise ConfigError(f"peer.total_timesteps={cfg.peer.total_timesteps}: must be >= 1")
    average = float(cfg.trainer.policy_average)
    if average > 0:  # SB3 trains, evaluates and keeps its own weights: no average to keep
        raise ConfigError(
            f"trainer.policy_average={average}: must be 0 for a peer (SB3 keeps the weights it"
            " trains, not an average of them)"
        )
    noise = cfg.peer.action_noise_std
    if noise is not None and (cfg.peer.algo != "td3" or not noise > 0):
        raise ConfigError(f"peer.action_noise_std={noise}: TD3 only, and > 0 (or null)")


def make_model(cfg: DictConfig, loop):
    """The SB3 model on env.batch_size copies of the plants (peer.vec_env: one batched env,
    rlsmc/training/gym_vec_env.py, or a DummyVecEnv of PlantGyms), seeded with cfg.seed."""
    from stable_baselines3 import SAC, TD3
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.noise import NormalActionNoise

    from rlsmc.training.env import make_env
    from rlsmc.training.gym_env import PlantGym
    from rlsmc.training.gym_vec_env import BatchedPlantVecEnv

    bound = float(cfg.peer.action_bound)
    if cfg.peer.vec_env == "batched":
        venv = BatchedPlantVecEnv(make_env(cfg.env, loop), action_bound=bound)
    else:
        venv = make_vec_env(
            lambda: PlantGym(loop, cfg.env, action_bound=bound), n_envs=int(cfg.env.batch_size)
        )
    kwargs = dict(OmegaConf.to_container(cfg.peer.kwargs, resolve=True))
    if cfg.peer.action_noise_std is not None:  # in SB3's scaled action space [−1, 1]
        std = float(cfg.peer.action_noise_std)
        kwargs["action_noise"] = NormalActionNoise(np.zeros(1), np.full(1, std))
    algo = {"td3": TD3, "sac": SAC}[cfg.peer.algo]
    try:
        return algo("MlpPolicy", venv, seed=int(cfg.seed), device=cfg.device, verbose=0, **kwargs)
    except TypeError as err:
        raise ConfigError(f"peer.kwargs={kwargs}: {algo.__name__} rejects them ({err})") from None


def _chunk(cfg: DictConfig, copies: int) -> int | None:
    """Env samples between two checkpoints (None: no checkpoints): trainer.checkpoint_every ×
    env.horizon, rounded up to whole steps of the `copies` env copies."""
    every = int(cfg.trainer.checkpoint_every)
    if not every:
        return None
    return -(-every * int(cfg.env.horizon) // copies) * copies


def _callback(on_step):
    from stable_baselines3.common.callbacks import BaseCallback

    class Hook(BaseCallback):
        def _on_step(self) -> bool:
            on_step(self.num_timesteps, self.locals["dones"], self.locals["infos"])
            return True

    return Hook()


def train_peer(cfg: DictConfig) -> dict:
    """Train cfg.peer.algo on the coupled plants; returns (and writes) the run's metrics."""
    t_start = time.perf_counter()
    _check(cfg)
    resume = load_peer_checkpoint(cfg.trainer.resume) if cfg.trainer.resume else None
    if resume is not None:
        check_resumable(resume["config"], cfg)
        record_budget(cfg.trainer.resume, resume["config"], cfg)
    make_tolerances(cfg.eval)  # a bad tolerance fails before training, not at its end
    torch.set_num_threads(int(cfg.threads))
    physics = make_physics(cfg)
    loop = make_loop(cfg, physics, compile=False)
    eval_starts = named_starts(cfg, loop.order)
    model = make_model(cfg, loop)
    module = peer_actor(model)
    device = model.device
    out = Path(cfg.trainer.resume) if resume is not None else Path(cfg.paths.output_dir)
    counters = Counters()
    best: dict[str, dict] = {}
    if resume is not None:  # after every seeding of the model's construction
        restore_peer(resume, model, model.env, counters, cfg.trainer.resume)
        best.update(resume["best"])
    logger = Logger(cfg.logger, out, purge_step=counters.env_steps if resume else None)
    if resume is None:
        logger.text("config", f"```yaml\n{OmegaConf.to_yaml(cfg)}\n```")
    keep_best = cfg.trainer.keep == "best"
    selection = Selection(cfg, loop)

    def policy(obs: torch.Tensor) -> torch.Tensor:
        return module(obs.to(device)).reshape(-1).cpu()

    nominal = rollout_starts(
        loop, zero_policy, eval_starts, cfg.eval.xhat0, int(cfg.eval.horizon), cfg.env
    )

    def evaluate(out_dir: Path | None = None, log: bool = True) -> dict:
        results = evaluate_policy(
            cfg,
            loop,
            policy,
            eval_starts,
            nominal,
            logger if log else None,
            counters.env_steps,
            out_dir,
        )
        rms = results["train_start"]["rms_e"][0]
        threshold = float(cfg.trainer.threshold_rms_e1)
        if counters.episodes_to_threshold is None and rms <= threshold:
            counters.episodes_to_threshold = counters.episodes
        if selection.improved(rms, counters, policy, logger if log else None, counters.env_steps):
            counters.best_episode = counters.episodes
            best["actor"] = copy.deepcopy(model.actor.state_dict())
        return results

    t_wall0 = time.perf_counter() - counters.wall_time_s
    every, budget = int(cfg.trainer.eval_every), sample_budget(cfg)

    def checkpoint() -> None:
        counters.wall_time_s = time.perf_counter() - t_wall0
        save_peer_checkpoint(out, peer_state(cfg, model, model.env, counters, best))

    def on_step(env_steps: int, dones, infos) -> None:
        counters.env_steps = env_steps
        for done, info in zip(dones, infos, strict=True):
            if not done:
                continue
            counters.episodes += 1
            counters.returns.append(info["episode_return"])  # float64 (Monitor's is rounded)
            counters.diverged_episodes += int(info.get("diverged", False))
            elapsed = max(time.perf_counter() - t_wall0, 1e-9)
            scalars = {
                "train/episode_return": counters.returns[-1],
                "train/episode_length": int(info["episode"]["l"]),
                "train/diverged_episodes": counters.diverged_episodes,
                "time/env_steps_per_s": env_steps / elapsed,
                "time/wall_s": elapsed,
            }
            logger.scalars(scalars, env_steps)
            if every and counters.episodes % every == 0 and env_steps < budget:
                evaluate()  # not at the budget's end: the final evaluation follows

    callback, chunk = _callback(on_step), _chunk(cfg, model.env.num_envs)
    while model.num_timesteps < budget:  # SB3's learn, cut into chunks between checkpoints
        steps = budget - model.num_timesteps
        model.learn(min(steps, chunk or steps), callback=callback, reset_num_timesteps=False)
        if chunk and model.num_timesteps < budget:
            checkpoint()
    # Final deterministic evaluation of the last policy, or of the best evaluated one when
    # trainer.keep=best (on the training start, or on trainer.selection_suite), as the trainer.
    final = evaluate(out_dir=None if keep_best else out)
    if chunk:  # the last policy's state: a run trained on past its budget goes on from it
        checkpoint()
    if keep_best and "actor" in best:
        model.actor.load_state_dict(best["actor"])
        final = evaluate(out_dir=out, log=False)
    if selection.active:  # once, after selection: the kept policy
        final["suites"] = selection.report(policy, out)
    counters.wall_time_s = time.perf_counter() - t_wall0
    export_peer_policy(out, module.to("cpu"), cfg, loop.order)
    metrics = {
        "final": final,
        "episodes_to_threshold": counters.episodes_to_threshold,
        "policy_kept": cfg.trainer.keep,
        "policy_episode": counters.best_episode
        if keep_best and "actor" in best
        else counters.episodes,
        "threshold_rms_e1": float(cfg.trainer.threshold_rms_e1),
        "episodes": counters.episodes,
        "env_steps": counters.env_steps,
        "diverged_episodes": counters.diverged_episodes,
        "episode_returns": counters.returns,
        "wall_time_s": counters.wall_time_s,
        "process_wall_s": time.perf_counter() - t_start,
        "seed": int(cfg.seed),
        "machine": machine_info(int(cfg.threads)),
        "peer": {
            "algo": cfg.peer.algo,
            "library": f"stable-baselines3 {package_version('stable-baselines3')}",
            "total_timesteps": budget,
            "action_bound": float(cfg.peer.action_bound),
            "hyperparameters": _hyperparameters(model),
        },
    }
    write_json(out / "metrics.json", metrics)
    logger.hparams(run_hparams(cfg, job_overrides()), hparam_metrics(metrics))
    logger.close()
    return metrics


def _hyperparameters(model) -> dict:
    """The SB3 settings the model trained with (its defaults unless peer.kwargs set them)."""
    out = {k: getattr(model, k) for k in RECORDED if hasattr(model, k)}
    out["net_arch"] = model.policy.net_arch
    out["action_noise"] = None if model.action_noise is None else repr(model.action_noise)
    return {k: v if isinstance(v, int | float | str | None) else str(v) for k, v in out.items()}


def export_peer_policy(out: Path, module, cfg: DictConfig, order: int) -> None:
    """policy.pt (+ policy.onnx) and policy.json of the peer's deterministic actor, in the layout
    of our runs' export (policy_io.export_run_policy) plus what rebuilds the network."""
    obs_dim = module.net[0].in_features
    meta = {
        "features": list(cfg.env.features),
        "observation": observation_layout(list(cfg.env.features), order),
        "obs_dim": obs_dim,
        "output": "u1",
        "actor": f"sb3_{cfg.peer.algo}",
        "surface": [float(a) for a in cfg.smc.surface],
        "ts": float(cfg.env.ts),
        "forward": "forward(obs: Tensor[B, obs_dim] float32) -> Tensor[B, 1] (u1)",
        "action_bound": [float(module.low), float(module.high)],
        "action_map": "u1 = clamp(low + (net(obs) + 1)(high − low)/2, low, high)",
    }
    save_policy(out, module.eval(), torch.zeros(2, obs_dim), meta)
