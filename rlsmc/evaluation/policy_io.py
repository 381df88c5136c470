"""The exported deterministic policy, stored as data (docs/policy-format.md):

- policy.pt: the actor's state dict (name -> tensor), written by torch.save and read back with
  torch.load(weights_only=True);
- policy.json: "format": "state_dict", "network": the actor's class and arguments (its `spec`,
  rlsmc/agent/networks.py), the observation's layout and what the policy was trained on;
- policy.onnx: the same function as an ONNX graph (input "observation", output "u1", dynamic
  batch; written when the `onnx` package is installed: pip install '.[export]').

Loading rebuilds the actor with rlsmc's own classes and checks the file's tensors against it:
nothing in a run dir is run as code. A policy.pt of an older rlsmc (TorchScript) is refused;
scripts/migrate_policy.py rewrites a trusted one."""

from __future__ import annotations

import importlib.util
import io
import math
import warnings
import zipfile
from pathlib import Path
from typing import Any

import torch
from omegaconf import OmegaConf

from rlsmc.agent.networks import ACTOR_CLASSES, actor_from_spec
from rlsmc.runtime.errors import ConfigError
from rlsmc.runtime.io import atomic_open, first_line, load_refusal, read_json, write_json
from rlsmc.sim.observation import observation_layout

FORMAT = "state_dict"  # policy.json "format": policy.pt is a state dict, "network" its actor
# The arguments of each actor class in policy.json "network", and their kinds.
SPEC = {
    "SMCActor": {
        "obs_dim": "width",
        "e_index": "indices",
        "surface": "numbers",
        "hidden": "widths",
        "linear": "width",
        "squash": "squash",
        "mu_scale": "number",
    },
    "SMCAffineActor": {
        "obs_dim": "width",
        "e_index": "indices",
        "u_hat_index": "indices",
        "trunk_index": "indices",
        "surface": "numbers",
        "hidden": "widths",
        "linear": "width",
        "squash": "squash",
        "mu_scale": "number",
        "gain_scale": "number",
    },
    "MLPActor": {"obs_dim": "width", "hidden": "widths", "linear": "width"},
    "SequentialActor": {"obs_dim": "width", "layers": "layers", "low": "number", "high": "number"},
}
# Arguments a class takes only when set (SMCActor: actor.inputs).
OPTIONAL_SPEC = {"SMCActor": {"trunk_index": "indices"}}
assert set(SPEC) == set(ACTOR_CLASSES)


def save_policy(
    folder: str | Path, module: torch.nn.Module, example: torch.Tensor, meta: dict
) -> None:
    """policy.pt (the module's state dict), policy.onnx and policy.json (`meta` plus the format
    and the module's spec) into `folder`; `module` is an actor of rlsmc.agent.networks."""
    folder = Path(folder)
    save_weights(folder, module)
    onnx = "policy.onnx" if export_onnx(folder, module, example) else None
    write_json(folder / "policy.json", policy_meta(meta, module) | {"onnx": onnx})


def save_weights(folder: str | Path, module: torch.nn.Module) -> None:
    """policy.pt: the module's state dict (name -> CPU tensor), nothing else."""
    weights = {k: v.detach().cpu().clone() for k, v in module.state_dict().items()}
    with atomic_open(Path(folder) / "policy.pt", "wb") as fh:
        torch.save(weights, fh)


def policy_meta(meta: dict, module: torch.nn.Module) -> dict:
    """policy.json's content: `meta`, the format and the actor's spec ("network")."""
    return {**meta, "format": FORMAT, "network": dict(module.spec)}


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


def load_policy(run_dir: str | Path | None, features: list[str]) -> tuple[torch.nn.Module, dict]:
    """The policy of a training run dir as (actor, policy.json): the actor rebuilt from
    policy.json's "network" with rlsmc's classes, its weights from policy.pt (tensors only);
    anything that is not such a pair is a ConfigError naming policy.run_dir."""
    if run_dir is None:
        raise ConfigError("policy.run_dir=null: controller=policy needs a trained run dir")
    folder = Path(run_dir)
    where = f"policy.run_dir={run_dir}"
    for name in ("policy.pt", "policy.json"):
        if not (folder / name).is_file():
            raise ConfigError(f"{where}: no {name} there")
    try:
        meta = read_json(folder / "policy.json")
    except ConfigError as err:
        reason = str(err).removeprefix(f"{folder / 'policy.json'}: ")
        raise ConfigError(f"{where}: unreadable policy (policy.json: {reason})") from None
    if not isinstance(meta, dict):
        raise ConfigError(f"{where}: unreadable policy (policy.json: no object)")
    if is_torchscript(folder / "policy.pt"):
        raise ConfigError(
            f"{where}: policy.pt is TorchScript, a program (rlsmc before policies were stored"
            " as data) and rlsmc runs no code from a run dir; rewrite a run dir you trust with"
            f" python scripts/migrate_policy.py {run_dir}"
        )
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            weights = torch.load(folder / "policy.pt", map_location="cpu", weights_only=True)
    except Exception as err:  # a truncated file, a foreign pickle, an object that is not data
        raise ConfigError(f"{where}: unreadable policy (policy.pt: {load_refusal(err)})") from None
    if meta.get("format") != FORMAT:
        raise ConfigError(
            f"{where}: unreadable policy (policy.json: format={meta.get('format')!r}, this"
            f" rlsmc reads {FORMAT!r})"
        )
    try:
        module = _rebuild(meta, weights)
    except (KeyError, TypeError, ValueError, RuntimeError) as err:
        raise ConfigError(
            f"{where}: policy.json does not match policy.pt ({first_line(err, 120)})"
        ) from None
    if list(meta.get("features", [])) != list(features):
        seen = meta.get("features")
        raise ConfigError(f"env.features={list(features)}: the policy in {run_dir} observes {seen}")
    return module, meta


def is_torchscript(path: Path) -> bool:
    """A TorchScript archive: a zip with <name>/constants.pkl and code/ (torch.jit.save's)."""
    try:
        with zipfile.ZipFile(path) as archive:
            names = archive.namelist()
    except (OSError, zipfile.BadZipFile, ValueError):
        return False
    return any(n.split("/", 1)[-1] == "constants.pkl" for n in names)


def _rebuild(meta: dict, weights: Any) -> torch.nn.Module:
    """The actor meta["network"] describes, holding `weights`: built on the meta device (no
    memory for whatever sizes the file claims), then the file's tensors assigned, after their
    names, shapes and dtypes matched the built actor's exactly."""
    spec = meta.get("network")
    if not isinstance(spec, dict) or spec.get("class") not in SPEC:
        raise ValueError(f"network.class: must be one of {', '.join(SPEC)}")
    kinds = SPEC[spec["class"]]
    optional = {k: v for k, v in OPTIONAL_SPEC.get(spec["class"], {}).items() if k in spec}
    kinds = kinds | optional
    given = set(spec) - {"class"}
    if given != set(kinds):
        other = sorted(given ^ set(kinds))[0]
        raise KeyError(f"network.{other}: {'unknown' if other in given else 'missing'}")
    for key, kind in kinds.items():
        _check_spec_value(spec[key], kind, f"network.{key}")
    if spec["obs_dim"] != meta.get("obs_dim"):
        raise ValueError(f"network.obs_dim={spec['obs_dim']}: obs_dim is {meta.get('obs_dim')}")
    for name in ("e_index", "u_hat_index", "trunk_index"):
        if any(i >= spec["obs_dim"] for i in spec.get(name, [])):
            raise ValueError(f"network.{name}={spec[name]}: beyond obs_dim")
    if "e_index" in spec:
        if len(spec["e_index"]) != len(spec["surface"]):
            raise ValueError("network.e_index, network.surface: not one index per coefficient")
    with torch.device("meta"):
        module = actor_from_spec(spec)
    want = module.state_dict()
    if not isinstance(weights, dict) or set(weights) != set(want):
        got = sorted(map(str, weights)) if isinstance(weights, dict) else type(weights).__name__
        raise ValueError(f"policy.pt holds {got}, the network {sorted(want)}")
    for name, ref in want.items():
        value = weights[name]
        if not isinstance(value, torch.Tensor) or value.layout != torch.strided:
            raise TypeError(f"policy.pt {name}: not a dense tensor")
        if value.shape != ref.shape or value.dtype != ref.dtype:
            raise ValueError(
                f"policy.pt {name}: {value.dtype} {list(value.shape)}, the network's"
                f" {ref.dtype} {list(ref.shape)}"
            )
    module.load_state_dict(weights, strict=True, assign=True)
    for name in ("e_index", "u_hat_index", "trunk_index", "surface"):
        held = module.get_buffer(name) if name in spec else None
        if held is not None and not torch.equal(held, torch.tensor(spec[name], dtype=held.dtype)):
            raise ValueError(f"network.{name}={spec[name]}: policy.pt holds {held.tolist()}")
    return module.eval().requires_grad_(False)


def _check_spec_value(value: Any, kind: str, where: str) -> None:
    def is_int(v: Any) -> bool:
        return isinstance(v, int) and not isinstance(v, bool)

    def is_number(v: Any) -> bool:
        return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)

    ok = {
        "width": lambda v: is_int(v) and v >= 1,
        "widths": lambda v: isinstance(v, list) and all(is_int(x) and x >= 1 for x in v),
        "indices": lambda v: isinstance(v, list) and all(is_int(x) and x >= 0 for x in v),
        "numbers": lambda v: isinstance(v, list) and all(is_number(x) for x in v),
        "number": is_number,
        "squash": lambda v: v in ("tanh", "sigmoid"),
        "layers": lambda v: isinstance(v, list) and all(map(_is_layer, v)),
    }[kind](value)
    if not ok:
        raise ValueError(f"{where}={value!r}: not a valid {kind}")


def _is_layer(v: Any) -> bool:
    """{"linear": [in, out]} with widths >= 1, or {"activation": "relu" | "tanh"}."""
    if not isinstance(v, dict) or len(v) != 1:
        return False
    if "activation" in v:
        return v["activation"] in ("relu", "tanh")
    io_ = v.get("linear")
    return (
        isinstance(io_, list)
        and len(io_) == 2
        and all(isinstance(w, int) and not isinstance(w, bool) and w >= 1 for w in io_)
    )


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
    average = float(cfg.trainer.policy_average)
    if average > 0:  # the weights are the average of the iterates (rlsmc/agent/weight_average.py)
        meta["policy_average"] = average
    save_policy(out, module, example, meta)
    actor.module.to(cfg.device)
