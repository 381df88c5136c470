"""A population's agents as configs: agent k is exactly the single run of its own config (its
seed, its per-agent values, its run dir <run dir>/agent_<k>/, rlsmc/config/population.py)."""

from __future__ import annotations

import shutil
from pathlib import Path

from omegaconf import DictConfig, OmegaConf, open_dict

from rlsmc.config.population import POPULATION_KEYS, agent_seeds, per_agent_values
from rlsmc.runtime.io import atomic_open
from rlsmc.runtime.preflight import override_key
from rlsmc.runtime.provenance import job_overrides, write_provenance


def agent_configs(cfg: DictConfig, out: Path) -> list[DictConfig]:
    """Agent k's config: the population's with its seed, its per-agent values, population 1,
    trainer.resume unset, no progress bar, paths.output_dir = out/agent_<k>."""
    seeds, values = agent_seeds(cfg), per_agent_values(cfg)
    configs = []
    for k, seed in enumerate(seeds):
        agent = OmegaConf.create(OmegaConf.to_container(cfg, resolve=True))
        with open_dict(agent):
            agent.pop("hydra", None)
            agent.seed = seed
            agent.trainer.population = 1
            agent.trainer.population_seeds = None
            agent.trainer.population_values = {}
            agent.trainer.resume = None
            agent.trainer.progress = False
            agent.paths.output_dir = str(out / f"agent_{k}")
            for key, vals in values.items():
                OmegaConf.update(agent, key, vals[k])
        configs.append(agent)
    return configs


def agent_overrides(cfg: DictConfig, k: int) -> list[str]:
    """Agent k's overrides as a single run's: the population's without its own keys, the seed
    and the keys it sets per agent, then agent k's values of those (what report.py groups by).
    A per-agent-able key set for the whole population (`env.q_u=0.1` in a sweep) stays."""
    values = {key: vals[k] for key, vals in per_agent_values(cfg).items()}
    own = (*POPULATION_KEYS, "seed", *values)
    kept = [o for o in job_overrides() if override_key(o) not in own]
    return [*kept, *(f"{key}={v:g}" for key, v in values.items()), f"seed={agent_seeds(cfg)[k]}"]


def write_agent_dir(root: Path, cfg: DictConfig, agent: DictConfig, k: int) -> Path:
    """<root>/agent_<k>/ as a single run's dir starts: .hydra/ (config, overrides, the job's
    hydra.yaml), versions.json and config.resolved.yaml."""
    out = Path(agent.paths.output_dir)
    hydra_dir = out / ".hydra"
    hydra_dir.mkdir(parents=True, exist_ok=True)
    with atomic_open(hydra_dir / "config.yaml") as fh:
        fh.write(OmegaConf.to_yaml(agent))
    with atomic_open(hydra_dir / "overrides.yaml") as fh:
        fh.write(OmegaConf.to_yaml(OmegaConf.create(agent_overrides(cfg, k))))
    if (root / ".hydra" / "hydra.yaml").is_file():
        shutil.copyfile(root / ".hydra" / "hydra.yaml", hydra_dir / "hydra.yaml")
    else:
        with atomic_open(hydra_dir / "hydra.yaml") as fh:
            fh.write("hydra:\n  job:\n    name: train\n")
    write_provenance(out, agent, int(agent.seed))
    return out
