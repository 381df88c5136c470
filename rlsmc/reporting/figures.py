"""The run's figures (docs/evaluation.md): PNG under <run dir>/figures/ and TensorBoard images.

- closed_loop_<start>.png — paper Fig. 4 (train_start) and Fig. 6 (generalisation, [2, −1]):
  original states with the reference, û and u1; simplified states; e with the controller and
  with the nominal law alone;
- returns.png — paper Fig. 5 (return per episode; training runs); returns_mean_std.png over
  several runs (mean ± std band);
- robustness_grid.png — RMS e1 over a grid of initial conditions, one batched rollout;
- robustness_mismatch.png — RMS e1 against the mismatch scale, per named start;
- robustness.json — the numbers of both robustness figures.

scripts/figures.py <run dir> … runs `main`: a training run (policy.pt) is drawn with its policy,
an evaluation run with its `controller`.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from pathlib import Path

import matplotlib.pyplot as plt
import yaml
from omegaconf import DictConfig, OmegaConf, open_dict
from omegaconf.errors import OmegaConfBaseException

from rlsmc.evaluation.policy_io import load_policy
from rlsmc.evaluation.robustness import grid_axes, rms_e1_grid, rms_e1_vs_mismatch
from rlsmc.evaluation.rollout import Controller, rollout_starts, zero_policy
from rlsmc.reporting.plots import (
    closed_loop_figure,
    mismatch_figure,
    returns_figure,
    robustness_map_figure,
)
from rlsmc.runtime.errors import ConfigError
from rlsmc.runtime.io import atomic_open, first_line, read_json, write_json
from rlsmc.sim.physics import make_loop, make_physics

CONF = Path(__file__).resolve().parents[2] / "conf"


def write_figures(
    cfg: DictConfig,
    controller: Controller,
    folder: str | Path,
    returns: Sequence[float] | None = None,
    logger=None,
    step: int = 0,
) -> dict[str, Path]:
    """Draw every figure of `controller` under cfg into `folder`; also to `logger` if given."""
    folder = Path(folder)
    physics = make_physics(cfg)
    loop = make_loop(cfg, physics, law=controller.law)
    nominal = make_loop(cfg, physics, law="nominal")
    starts = {name: [float(v) for v in x0] for name, x0 in cfg.eval.starts.items()}
    horizon, xhat0 = int(cfg.eval.horizon), cfg.eval.xhat0
    x1, x2 = grid_axes(cfg.figures.grid)
    scales = [float(s) for s in cfg.figures.mismatch_scales]

    trajs = rollout_starts(loop, controller.policy, starts, xhat0, horizon, cfg.env)
    base = rollout_starts(nominal, zero_policy, starts, xhat0, horizon, cfg.env)
    grid = rms_e1_grid(loop, controller.policy, x1, x2, xhat0, horizon, cfg.env)
    sweep = rms_e1_vs_mismatch(cfg, controller.law, controller.policy, scales, starts)

    figs = {
        f"closed_loop_{name}": closed_loop_figure(
            trajs[name], base[name], f"{controller.name} from x0 = {x0} ({name})"
        )
        for name, x0 in starts.items()
    }
    if returns:
        figs["returns"] = returns_figure([list(returns)])
    figs["robustness_grid"] = robustness_map_figure(
        x1, x2, grid, f"{controller.name}: RMS $e_1$ over initial conditions"
    )
    figs["robustness_mismatch"] = mismatch_figure(
        scales, sweep, f"{controller.name}: RMS $e_1$ against the mismatch"
    )
    paths = {name: save_png(fig, folder / f"{name}.png") for name, fig in figs.items()}
    if logger is not None:
        for name, fig in figs.items():
            logger.figure(f"figures/{name}", fig, step)
    for fig in figs.values():
        plt.close(fig)
    write_json(
        folder / "robustness.json",
        {
            "controller": controller.name,
            "law": controller.law,
            "grid": {"x1": x1.tolist(), "x2": x2.tolist(), "rms_e1": grid.tolist()},
            "mismatch": {"scales": scales, "rms_e1": sweep},
        },
    )
    paths["robustness"] = folder / "robustness.json"
    return paths


def save_png(fig, path: Path) -> Path:
    with atomic_open(path, "wb") as fh:
        fig.savefig(fh, format="png", dpi=110)
    return path


def run_config(run_dir: Path, overrides: Sequence[str] = ()) -> DictConfig:
    """The composed config a run saved (.hydra/config.yaml), with figure defaults for runs made
    before `figures` existed, and key=value overrides."""
    path = run_dir / ".hydra" / "config.yaml"
    if not path.is_file():
        raise ConfigError(f"{run_dir}: no .hydra/config.yaml there (not a run dir)")
    cfg = load_config(path)
    with open_dict(cfg):
        if "figures" not in cfg:
            cfg.figures = OmegaConf.load(CONF / "figures" / "default.yaml")
        cfg.paths.output_dir = str(run_dir)
    try:
        return OmegaConf.merge(cfg, OmegaConf.from_dotlist(list(overrides)))
    except Exception as err:  # an unknown key or a bad value type in an override
        raise ConfigError(f"{' '.join(overrides)}: {str(err).splitlines()[0]}") from None


def load_config(path: Path) -> DictConfig:
    """A run's saved config (YAML through OmegaConf's loader, a yaml.SafeLoader: a
    `!!python/...` tag is an error, not a call); not a mapping, or unreadable: ConfigError."""
    try:
        cfg = OmegaConf.load(path)
    except (OSError, UnicodeDecodeError, yaml.YAMLError, OmegaConfBaseException) as err:
        raise ConfigError(f"{path}: unreadable YAML ({first_line(err)})") from None
    if not isinstance(cfg, DictConfig):
        raise ConfigError(f"{path}: not a config (a YAML mapping)")
    return cfg


def _numbers(values) -> bool:
    return isinstance(values, list) and all(
        isinstance(v, int | float) and not isinstance(v, bool) for v in values
    )


def run_controller(cfg: DictConfig, run_dir: Path) -> Controller:
    """A training run's exported policy on the nominal law, or an evaluation run's controller."""
    if (run_dir / "policy.pt").is_file():
        module, _ = load_policy(run_dir, list(cfg.env.features))

        def policy(obs):
            return module(obs).reshape(-1)

        return Controller("policy", "nominal", policy)
    if "controller" in cfg:
        from rlsmc.evaluation.run import make_controller  # the evaluate script's own rules

        return make_controller(cfg)
    raise ConfigError(f"{run_dir}: neither a policy.pt nor a `controller` to draw")


def figures_for_runs(
    runs: Sequence[Path], overrides: Sequence[str] = (), out: Path | None = None
) -> list[Path]:
    """Every run's figures in <run>/figures/; over several training runs also Fig. 5 as a
    mean ± std band (returns_mean_std.png in `out`, default the runs' common parent)."""
    written: list[Path] = []
    all_returns = []
    for run in runs:
        cfg = run_config(run, overrides)
        returns = None
        if (run / "metrics.json").is_file():
            metrics = read_json(run / "metrics.json")
            returns = metrics.get("episode_returns") if isinstance(metrics, dict) else None
            if returns is not None and not _numbers(returns):
                raise ConfigError(f"{run / 'metrics.json'}: episode_returns is not a number list")
        if returns:
            all_returns.append(returns)
        paths = write_figures(cfg, run_controller(cfg, run), run / "figures", returns)
        written += list(paths.values())
    if len(all_returns) >= 2:
        folder = out or Path(os.path.commonpath([str(r.resolve()) for r in runs]))
        fig = returns_figure(all_returns)
        written.append(save_png(fig, Path(folder) / "returns_mean_std.png"))
        plt.close(fig)
    return written


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="scripts/figures.py",
        description="Write a run's figures (PNG) into <run dir>/figures/.",
    )
    parser.add_argument("args", nargs="+", help="run dirs, then optional key=value overrides")
    parser.add_argument("--out", type=Path, help="folder of the mean ± std returns figure")
    ns = parser.parse_args(argv)
    overrides = [a for a in ns.args if "=" in a and not Path(a).is_dir()]
    runs = [Path(a) for a in ns.args if a not in overrides]
    try:
        for path in figures_for_runs(runs, overrides, ns.out):
            print(path)
    except ConfigError as err:
        print(f"rlsmc: error: {err}", file=sys.stderr)
        return 2
    return 0
