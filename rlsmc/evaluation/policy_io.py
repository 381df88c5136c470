"""The exported deterministic policy: policy.pt (TorchScript, obs [B, d] -> u1 [B, 1]),
policy.onnx (the same graph as ONNX, input "observation", output "u1", dynamic batch; written
when the `onnx` package is installed: pip install '.[export]') and policy.json (the
observation's layout and what the policy was trained on)."""

from __future__ import annotations

import importlib.util
import io
import json
import warnings
from pathlib import Path

import torch
from omegaconf import OmegaConf

from rlsmc.runtime.errors import ConfigError
from rlsmc.runtime.io import atomic_open, write_json
from rlsmc.sim.observation import observation_layout


def save_policy(
    folder: str | Path, module: torch.nn.Module, example: torch.Tensor, meta: dict
) -> None:
    folder = Path(folder)
    with (
        warnings.catch_warnings()
    ):  # TorchScript is deprecated upstream but still the portable form
        warnings.simplefilter("ignore", FutureWarning)
        scripted = torch.jit.trace(module.eval(), example, check_trace=False)
        with atomic_open(folder / "policy.pt", "wb") as fh:
            torch.jit.save(scripted, fh)
    meta = {**meta, "onnx": "policy.onnx" if export_onnx(folder, module, example) else None}
    write_json(folder / "policy.json", meta)


def onnx_available() -> bool:
    return importlib.util.find_spec("onnx") is not None


def export_onnx(folder: str | Path, module: torch.nn.Module, example: torch.Tensor) -> bool:
    """policy.onnx from the module (TorchScript-based exporter: no onnxscript needed, but the
    `onnx` package is); False when `onnx` is not installed."""
    if not onnx_available():
        return False
    buf = io.BytesIO()
    with warnings.catch_warnings():  # the TorchScript-based exporter is deprecated upstream
        warnings.simplefilter("ignore", DeprecationWarning)
        torch.onnx.export(
            module.eval(),
            (example,),
            buf,
            dynamo=False,
            input_names=["observation"],
            output_names=["u1"],
            dynamic_axes={"observation": {0: "batch"}, "u1": {0: "batch"}},
            opset_version=17,
        )
    with atomic_open(Path(folder) / "policy.onnx", "wb") as fh:
        fh.write(buf.getvalue())
    return True


def load_policy(
    run_dir: str | Path | None, features: list[str]
) -> tuple[torch.jit.ScriptModule, dict]:
    if run_dir is None:
        raise ConfigError("policy.run_dir=null: controller=policy needs a trained run dir")
    folder = Path(run_dir)
    for name in ("policy.pt", "policy.json"):
        if not (folder / name).is_file():
            raise ConfigError(f"policy.run_dir={run_dir}: no {name} there")
    try:
        meta = json.loads((folder / "policy.json").read_text())
        module = torch.jit.load(str(folder / "policy.pt"), map_location="cpu")
    except (OSError, RuntimeError, ValueError) as err:
        reason = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise ConfigError(f"policy.run_dir={run_dir}: unreadable policy ({reason})") from None
    if not isinstance(meta, dict):
        raise ConfigError(f"policy.run_dir={run_dir}: unreadable policy (policy.json: no object)")
    if list(meta.get("features", [])) != list(features):
        seen = meta.get("features")
        raise ConfigError(f"env.features={list(features)}: the policy in {run_dir} observes {seen}")
    return module, meta


def export_run_policy(out: Path, actor, env, cfg, order: int) -> None:
    """A trained run's deterministic actor into `out` (save_policy), with the observation layout
    and what it was trained on in policy.json; the actor stays on cfg.device."""
    obs_dim = env.observation_spec["observation"].shape[-1]
    example = torch.zeros(2, obs_dim)
    module = actor.module.to("cpu")
    meta = {
        "features": list(cfg.env.features),
        "observation": observation_layout(list(cfg.env.features), order),
        "obs_dim": obs_dim,
        "output": "u1",
        "actor": cfg.actor.name,
        "surface": [float(a) for a in cfg.smc.surface],
        "ts": float(cfg.env.ts),
        "forward": "forward(obs: Tensor[B, obs_dim] float32) -> Tensor[B, 1] (u1)",
    }
    draws = cfg.env.get("reference_draws")
    if draws is not None:  # trained on references drawn per episode, not only cfg.reference
        meta["reference_draws"] = OmegaConf.to_container(draws, resolve=True)
    save_policy(out, module, example, meta)
    actor.module.to(cfg.device)
