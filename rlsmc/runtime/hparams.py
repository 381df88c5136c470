"""A run's config as dotted keys, and the TensorBoard hparams a sweep's jobs are compared by."""

from __future__ import annotations

import numpy as np
from omegaconf import DictConfig, OmegaConf

# Overrides that do not change what a run computes, left out of the TensorBoard hparams.
NOT_HPARAMS = ("trainer.resume", "trainer.progress", "debug", "logger")


def flat_config(cfg: DictConfig) -> dict:
    """{"env.q_u": 0.01, …}: the resolved config's leaves by dotted key."""

    def walk(node, prefix):
        for k, v in node.items():
            key = f"{prefix}{k}"
            if isinstance(v, dict):
                yield from walk(v, key + ".")
            else:
                yield key, v

    return dict(walk(OmegaConf.to_container(cfg, resolve=True), ""))


def run_hparams(cfg: DictConfig, overrides: list[str]) -> dict:
    """TensorBoard hparams of a run: the seed and each key its overrides set (a sweep's swept
    keys among them), with the run's value; a config-group choice (+exp=…, actor=mlp) as named."""
    flat = flat_config(cfg)
    hp: dict = {"seed": int(cfg.seed)}
    for override in overrides:
        key, _, value = override.partition("=")
        key = key.lstrip("~+")
        if key.startswith(("hydra.", *NOT_HPARAMS)):
            continue
        leaf = flat.get(key, value)  # not a leaf: a group choice, named by its override
        hp[key] = leaf if isinstance(leaf, int | float | str | bool) else str(leaf)
    return hp


def hparam_metrics(metrics: dict) -> dict[str, float]:
    """The final numbers compared across a sweep's jobs (the finite ones)."""
    final, returns = metrics["final"], metrics["episode_returns"]
    values = {
        "hparam/rms_e1": final["train_start"]["rms_e"][0],
        "hparam/rms_e1_generalisation": final.get("generalisation", {}).get("rms_e", [None])[0],
        "hparam/mean_return_last10": float(np.mean(returns[-10:])) if returns else None,
        "hparam/episodes_to_threshold": metrics["episodes_to_threshold"],
    }
    return {k: float(v) for k, v in values.items() if v is not None and np.isfinite(v)}
