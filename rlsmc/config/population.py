"""A population's settings (trainer.population, population_seeds, population_values) read and
checked, one line each: the seeds, the per-agent values, and what a population cannot carry yet.

Per-agent values are limited to settings that leave every tensor shape alone and that the
batched update, noise and env carry per agent (PER_AGENT).
"""

from __future__ import annotations

from omegaconf import DictConfig, OmegaConf

from rlsmc.runtime.errors import ConfigError

PER_AGENT = (
    "env.q_u",
    "optim.actor_lr",
    "optim.critic_lr",
    "optim.tau",
    "exploration.sigma",
    "exploration.theta",
    "loss.gamma",
)
POPULATION_KEYS = ("trainer.population", "trainer.population_seeds", "trainer.population_values")


def population_size(cfg: DictConfig) -> int:
    return int(cfg.trainer.get("population", 1))


def per_agent_values(cfg: DictConfig) -> dict[str, list[float]]:
    """{dotted key: K values} from trainer.population_values (nested: {env: {q_u: [...]}})."""
    node = cfg.trainer.get("population_values") or {}
    plain = OmegaConf.to_container(node, resolve=True) if OmegaConf.is_config(node) else node
    K, out = population_size(cfg), {}

    def walk(value, path):
        if isinstance(value, dict):
            for k, v in value.items():
                walk(v, f"{path}.{k}" if path else str(k))
            return
        where = f"trainer.population_values.{path}"
        if path not in PER_AGENT:
            raise ConfigError(f"{where}: not a per-agent setting (one of {', '.join(PER_AGENT)})")
        ok = isinstance(value, list) and all(
            isinstance(v, int | float) and not isinstance(v, bool) for v in value
        )
        if not ok or len(value) != K:
            raise ConfigError(f"{where}={value!r}: must be a list of {K} numbers (one per agent)")
        out[path] = [float(v) for v in value]

    walk(plain, "")
    return out


def agent_seeds(cfg: DictConfig) -> list[int]:
    K, seeds = population_size(cfg), cfg.trainer.get("population_seeds")
    if seeds is None:
        return [int(cfg.seed) + k for k in range(K)]
    if len(seeds) != K:
        raise ConfigError(
            f"trainer.population_seeds={list(seeds)}: needs {K} seeds (trainer.population={K})"
        )
    return [int(s) for s in seeds]


def check_population(cfg: DictConfig) -> None:
    """What a population (K > 1) cannot carry yet, one line each; K = 1 takes no per-agent
    settings (it is the single run)."""
    K = population_size(cfg)
    if K == 1:
        for key in ("population_seeds", "population_values"):
            if cfg.trainer.get(key):
                raise ConfigError(f"trainer.{key}: needs trainer.population > 1")
        return
    refusals = {
        "optim.bf16_autocast": (bool(cfg.optim.bf16_autocast), "not with populations"),
    }
    for key, (refused, why) in refusals.items():
        if refused:
            value = OmegaConf.select(cfg, key)
            raise ConfigError(f"{key}={value!r}: {why} (trainer.population={K})")
    agent_seeds(cfg)
    per_agent_values(cfg)
